"""Error measures of a numerical pressure field against the exact one."""

from __future__ import annotations

import numpy as np


def relative_errors(p: np.ndarray, p_exact: np.ndarray, mask: np.ndarray, p_ref: float) -> dict:
    """rms and max of |p - p_exact| over ``mask``, relative to ``p_ref`` (Pa).

    Returns NaN entries when the mask is empty, so that an empty region never
    passes for a perfect one.
    """
    err = np.asarray(p, dtype=np.float64)[mask] - np.asarray(p_exact, dtype=np.float64)[mask]
    if err.size == 0:
        return {"rms_error_rel": float("nan"), "max_error_rel": float("nan"), "n_points": 0}
    return {
        "rms_error_rel": float(np.sqrt(np.mean(err**2)) / p_ref),
        "max_error_rel": float(np.max(np.abs(err)) / p_ref),
        "n_points": int(err.size),
    }


# ---------------------------------------------------------------------------
# Wave metrics: the error away from the fronts, at the fronts, and a fit of
# amplitude and phase of each incoming wave
# ---------------------------------------------------------------------------
#
# Every scene's exact solution is a superposition of sinusoidal waves, one per
# source zone z, entering the physical domain at x_ref(z) at t = 0 in direction
# d(z) = +-1 and reaching as far as its front x_f(z) = x_ref + d c0 t. The exact
# field is smooth except at the fronts (a kink: p is continuous, dp/dx jumps by
# A k) and next to the entry points (where the driven particles meet the free
# ones). With lambda = 2 pi c0 / omega the longest wavelength of the zones:
#
# * front window: the points of the physical domain within FRONT_MARGIN
#   (lambda / 4) of a front (a front just beyond the domain's end still has its
#   trailing ripples inside);
# * smooth region: the points of the physical domain that at least one wave has
#   reached, at least FRONT_MARGIN from every front and at least SOURCE_MARGIN
#   (lambda / 8) from every entry point. The silent region ahead of a front is
#   left out: the exact field is 0 there and would only dilute the rms.
#
# The margins are fixed multiples of the wavelength, not of h or dx, so that
# every configuration of a scene is measured on the same points.

FRONT_MARGIN_WAVELENGTHS = 0.25
SOURCE_MARGIN_WAVELENGTHS = 0.125


def _active(zones):
    return [z for z in zones if z.amplitude > 0]


def wavelength(zones, c0: float) -> float:
    """Longest wavelength 2 pi c0 / omega of the zones that carry a wave, m."""
    act = _active(zones)
    if not act:
        return float("nan")
    return max(2.0 * np.pi * c0 / z.omega for z in act)


def _travelled(x, zone, c0: float, t: float):
    """Distance into the domain along the zone's direction, and where the wave has arrived."""
    xi = zone.direction * (np.asarray(x, dtype=np.float64) - zone.x_ref)
    return xi, xi <= c0 * t


def wave_regions(x, t: float, zones, c0: float, physical) -> dict:
    """Masks ``smooth`` and ``front`` over ``x`` and the margins used (see the module notes above)."""
    x = np.asarray(x, dtype=np.float64)
    lo, hi = physical
    inside = (x >= lo) & (x <= hi)
    lam = wavelength(zones, c0)
    front_margin = FRONT_MARGIN_WAVELENGTHS * lam
    source_margin = SOURCE_MARGIN_WAVELENGTHS * lam
    act = _active(zones)
    reached = np.zeros(x.shape, dtype=bool)
    near_front = np.zeros(x.shape, dtype=bool)
    near_source = np.zeros(x.shape, dtype=bool)
    fronts = []
    for z in act:
        _, arrived = _travelled(x, z, c0, t)
        reached |= arrived
        x_front = z.x_ref + z.direction * c0 * t
        fronts.append(x_front)
        near_front |= np.abs(x - x_front) <= front_margin
        near_source |= np.abs(x - z.x_ref) <= source_margin
    smooth = inside & reached & ~near_front & ~near_source
    front = inside & near_front
    return {"smooth": smooth, "front": front, "fronts": fronts, "wavelength": lam,
            "front_margin": front_margin, "source_margin": source_margin}


def fit_waves(x, p, t: float, zones, c0: float, mask) -> list:
    """Least-squares amplitude and phase of each zone's wave in ``p`` over ``mask``.

    Fits p(x) = Σ_z A_z sin(omega_z t - d_z k_z (x - x_ref,z) + phi_z) over the
    points of ``mask``, each zone's term only where its wave has arrived, with
    omega, k and x_ref known. Returns, per zone, ``None`` for a zone without
    a wave (amplitude 0) or with no point in the mask, else a dict with
    ``amplitude`` A_z (Pa), ``amplitude_error_rel`` = A_z / A - 1 and
    ``phase_error_rad`` = phi_z wrapped to (-pi, pi]: phi > 0 means that the
    numerical wave leads the exact one (it travels too fast).
    """
    x = np.asarray(x, dtype=np.float64)[mask]
    p = np.asarray(p, dtype=np.float64)[mask]
    cols, owners = [], []
    for n, z in enumerate(zones):
        if z.amplitude <= 0:
            continue
        xi, arrived = _travelled(x, z, c0, t)
        if not arrived.any():
            continue
        psi = z.omega * t - (z.omega / c0) * xi
        cols += [np.where(arrived, np.sin(psi), 0.0), np.where(arrived, np.cos(psi), 0.0)]
        owners.append(n)
    out = [None] * len(zones)
    if not owners or x.size < 2 * len(owners):
        return out
    coef, *_ = np.linalg.lstsq(np.stack(cols, axis=1), p, rcond=None)
    for m, n in enumerate(owners):
        a, b = coef[2 * m], coef[2 * m + 1]
        amp = float(np.hypot(a, b))
        out[n] = {"amplitude": amp, "amplitude_error_rel": amp / zones[n].amplitude - 1.0,
                  "phase_error_rad": float(np.arctan2(b, a))}
    return out


def _worst(values):
    vals = [v for v in values if v is not None and np.isfinite(v)]
    return float(max(vals, key=abs)) if vals else float("nan")


def wave_metrics(x, p, p_exact, t: float, zones, c0: float, physical, p_ref: float) -> dict:
    """The error metrics beyond rms/max, for metrics.json (all relative numbers are of ``p_ref``).

    * ``rms_error_rel_smooth``: rms of p - p_exact over the smooth region;
    * ``front_overshoot_rel``: max |p - p_exact| over the front windows;
    * ``amplitude_error_rel``, ``phase_error_rad``: from :func:`fit_waves` over the
      smooth region, of the zone whose value is largest in magnitude (one wave:
      that wave's); per zone in ``*_zones`` (null for a zone without a wave).

    NaN (null in JSON) where a region is empty.
    """
    reg = wave_regions(x, t, zones, c0, physical)
    smooth = relative_errors(p, p_exact, reg["smooth"], p_ref)
    front = relative_errors(p, p_exact, reg["front"], p_ref)
    fits = fit_waves(x, p, t, zones, c0, reg["smooth"])
    amp = [f["amplitude_error_rel"] if f else None for f in fits]
    phase = [f["phase_error_rad"] if f else None for f in fits]
    return {
        "rms_error_rel_smooth": smooth["rms_error_rel"],
        "max_error_rel_smooth": smooth["max_error_rel"],
        "front_overshoot_rel": front["max_error_rel"],
        "amplitude_error_rel": _worst(amp),
        "phase_error_rad": _worst(phase),
        "amplitude_error_rel_zones": amp,
        "phase_error_rad_zones": phase,
        "n_points_smooth": smooth["n_points"],
        "n_points_front": front["n_points"],
        "smooth_front_margin_m": reg["front_margin"],
        "smooth_source_margin_m": reg["source_margin"],
    }
