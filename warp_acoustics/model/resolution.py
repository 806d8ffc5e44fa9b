"""The resolution check of every run, in every d: each source's highest significant frequency against dx.

A wave of frequency f in the slowest medium (c0_min) has the wavelength c0_min / f; the method
needs at least ``MIN_POINTS_PER_WAVELENGTH`` (below) spacings dx per wavelength.
Each point source is held to its :func:`~warp_acoustics.model.point_sources.resolution_frequency_hz`
(the highest frequency where its amplitude spectrum is at least half its peak: a Ricker's 1.64 f0,
a Gaussian's 0.833 f0, a tone's f0); each sounding plane-wave zone to omega / 2 pi. Below the
threshold the run is refused (ConfigError naming ``dx``, one line, naming the source), unless
``allow_under_resolved`` forces it: then the warnings are returned.
"""

from __future__ import annotations

import math
from typing import Sequence

from warp_acoustics.errors import ConfigError
from warp_acoustics.model.point_sources import RESOLUTION_LEVEL, resolution_frequency_hz

# Below 20 spacings per wavelength no configuration measured by
# benchmarks/resolution_limit.py (docs/data/resolution_limit.json: the default
# method, the paper's, the accurate and fast presets) keeps the rms error within
# 10 % of the amplitude over 4 wavelengths of travel.
MIN_POINTS_PER_WAVELENGTH = 20.0


def _zone_of(z):
    return getattr(z, "zone", z)  # a TransparentZone relaxes towards its SourceZone's wave


def moving_mach(source, c0: float) -> float:
    """The largest Mach number of a source on a line or circle path (0 for a fixed one, a function path, or one
    that would be refused as sonic: model/source_paths.check_mach says so)."""
    path = getattr(source, "path", None)
    if path is None or not path.moves or path.kind == "function":
        return 0.0
    mach = path.max_speed() / c0
    return mach if mach < 1.0 else 0.0


def check_resolution(sources: Sequence, zones: Sequence, c0_min: float, dx: float, allow: bool = False,
                     minimum: float = None) -> list:
    """Refuse (ConfigError naming ``dx``) a point source or a sounding zone with fewer than ``minimum``
    (default MIN_POINTS_PER_WAVELENGTH) spacings ``dx`` (m) per wavelength at ``c0_min`` (m/s,
    the slowest medium's); with ``allow``, the warnings (texts) instead."""
    if minimum is None:
        minimum = MIN_POINTS_PER_WAVELENGTH
    found = []
    for i, s in enumerate(sources):
        f = resolution_frequency_hz(s)
        what = (f"source {i} ({s.waveform}, f0 = {s.frequency:g} Hz" +
                ("" if s.waveform == "harmonic" else
                 f", content to {f:.4g} Hz where its spectrum falls to {RESOLUTION_LEVEL:g} of its peak") + ")")
        mach = moving_mach(s, c0_min)
        if mach > 0.0:  # a moving source is heard ahead at up to f / (1 - M): its shortest wave
            f = f / (1.0 - mach)
            what = what[:-1] + f", moving at Mach {mach:.3g}: heard at up to {f:.4g} Hz ahead)"
        found.append((what, f))
    for i, z in enumerate(_zone_of(z) for z in zones):
        if z.amplitude > 0:
            found.append((f"zone {i} (omega = {z.omega:g} rad/s, {z.omega / (2 * math.pi):.4g} Hz)",
                          z.omega / (2 * math.pi)))
    warnings = []
    for what, f in found:
        lam = c0_min / f
        ppw = lam / dx
        if ppw < minimum * (1.0 - 1e-9):
            text = (f"{what}: {ppw:.3g} points per wavelength (wavelength {lam:.4g} m at c0 = {c0_min:g} m/s, "
                    f"dx = {dx:g} m), fewer than the {minimum:g} the method needs (benchmarks/resolution_limit.py)")
            if not allow:
                raise ConfigError("dx", f"{text}; use dx <= {lam / minimum:.4g} m or a lower frequency, or force it "
                                  "with --allow-under-resolved (allow_under_resolved)")
            warnings.append(text)
    return warnings
