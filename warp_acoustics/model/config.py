"""The run's configuration: the method and execution options (:class:`SolverConfig`) and the medium.

:class:`SolverConfig` holds what every run of the solver (solver/simulation.py) reads — spacing,
kernel, h, CFL, the neighbour structure and search, precision, device, the guard's
settings and the accuracy options — and checks each field (:meth:`SolverConfig.validate`:
one ConfigError naming the first bad one and its allowed range). The stability limit
it checks is the 1D one; :func:`check_config` checks a config for the run's own
dimension (the solver calls it). :class:`Medium` is the resting fluid (c0, ρ0).
"""

from __future__ import annotations

import dataclasses
from dataclasses import asdict, dataclass

import warp as wp

from warp_acoustics.physics import accuracy, high_order
from warp_acoustics import validation
from warp_acoustics.errors import ConfigError
from warp_acoustics.physics.kernels import get_kernel
from warp_acoustics.physics.high_order import cfl_limit
from warp_acoustics.physics.stability import allowed_diffusion, max_stable_cfl

__all__ = ["SolverConfig", "Medium", "resolve_device", "PRECISIONS", "UPDATES", "SEARCHES", "DEFAULT_CFL",
           "STRUCTURES", "RENAMED", "check_config"]
#: run precisions: the Warp scalar of the state (and, on the search structure, of the geometry)
PRECISIONS = {"float32": wp.float32, "float64": wp.float64}
#: SolverConfig.search: how a structure that searches finds the neighbours
SEARCHES = ("hashgrid", "allpairs")
UPDATES = ("once", "every_step")
DEFAULT_CFL = 1.0
#: SolverConfig.structure: what the solver builds (structures/); ``auto`` lets the solver choose
STRUCTURES = ("auto", "lattice", "band", "csr")
#: old SolverConfig fields (scene files, flags, keywords) -> what replaced them, for a one-line refusal
RENAMED = {"neighbours": "is now two settings: search (hashgrid or allpairs: how neighbours are found) and "
                         "structure (auto, lattice, band or csr: what the solver builds)"}


@dataclass
class SolverConfig:
    """Numerical method and execution options.

    Attributes:
        dx: particle spacing, m.
        h_ratio: smoothing length over spacing, h = h_ratio dx (dimensionless).
        kernel: smoothing kernel name (see kernels.KERNELS).
        cfl: c0 dt / h (dimensionless); dt is then shortened so t_end is hit exactly.
        structure: the neighbour structure (structures/): ``auto`` (the solver's choice:
            the band in 1D; the lattice on an exact lattice in 2D/3D where it applies,
            else CSR; the search with ``update='every_step'``), ``lattice`` (fixed
            offsets, any d), ``band`` (d = 1 rows, the 1D fast path) or ``csr`` (any
            particle set, any d).
        search: how neighbours are found where a structure searches (the band and the
            CSR once, the search structure in every rate call): ``hashgrid``
            (``wp.HashGrid`` cell lists) or ``allpairs``. The lattice searches nothing.
        update: ``once`` — search once and keep the pair weights (particles are
            fixed); ``every_step`` — search and evaluate ∇W in every rate call (the
            search structure, structures/search.py).
        precision: ``float32`` or ``float64`` for positions and state.
        device: Warp device, ``cpu`` or ``cuda[:n]``.
        graph: capture the steps between checks into a graph.
        check_interval: steps between energy/finiteness checks (0: about 50 per run).
        energy_growth_limit: allowed energy over the supplied energy bound.
        allow_unstable: run even above the predicted CFL limit.
        progress: say on stderr what the run does: a start line, a note while kernels
            compile, a progress bar (off: silent; the ``warp_acoustics`` logger still
            gets the start line).
        allow_under_resolved: run scenes with fewer points per wavelength than the
            method carries (warned about and marked in metrics.json).
        allow_long_run: run scenes past the time their exact solution holds (likewise).
        correction: ``none`` or ``kgc`` (kernel gradient correction, see physics/accuracy.py).
        formulation: ``paper`` (eqs. (4), (5) with ρ = ρ0 + δρ) or ``linear`` (with ρ0).
        diffusion: δ-SPH density diffusion coefficient delta (0: none, the paper's scheme).
        diffusion_form: ``antuono`` (vanishes on linear fields) or ``molteni`` (a Laplacian).
        order: 2 (the SPH gradient) or 4 (the fitted fourth-order gradient of physics/high_order.py,
            folded into the stored weights; it includes what ``kgc`` does).
        time_correction: at order 4, fold the term (c0 dt)^2 / 24 ∇Δ into the same weights, which
            cancels leapfrog's O(dt^2) error (physics/high_order.leapfrog_term); order 2 reads it not.
        start_correction: at order 4, the opening half-kick takes the (dt^2/8) a(D(u^0)) term of u(dt/2)
            (solver/stepper.Stepper.start): a moving initial state then starts on the scheme's own wave;
            a start at rest is unchanged; order 2 reads it not.
    """

    dx: float = 0.05
    h_ratio: float = 2.0
    kernel: str = "cubic"
    cfl: float = DEFAULT_CFL
    search: str = "hashgrid"
    structure: str = "auto"
    update: str = "once"
    precision: str = "float64"
    device: str = "cpu"
    graph: bool = True
    check_interval: int = 0
    energy_growth_limit: float = 4.0
    allow_unstable: bool = False
    progress: bool = False
    allow_under_resolved: bool = False
    allow_long_run: bool = False
    correction: str = "none"
    formulation: str = "paper"
    diffusion: float = 0.0
    diffusion_form: str = "antuono"
    order: int = 2
    time_correction: bool = True
    start_correction: bool = True

    def validate(self) -> "SolverConfig":
        """Raise ConfigError naming the first bad parameter; return self."""
        validation.positive("dx", self.dx)
        validation.positive("h_ratio", self.h_ratio)
        kernel = get_kernel(self.kernel)
        validation.positive("cfl", self.cfl)
        validation.choice("search", self.search, SEARCHES)
        validation.choice("structure", self.structure, STRUCTURES)
        validation.choice("update", self.update, UPDATES)
        validation.choice("precision", self.precision, tuple(PRECISIONS))
        if not validation.finite("energy_growth_limit", self.energy_growth_limit) > 1.0:
            # leapfrog's energy oscillates about the conserved value: a limit <= 1 fails sound runs
            raise ConfigError("energy_growth_limit", f"must be a finite number > 1, got {self.energy_growth_limit!r}")
        validation.integer("check_interval", self.check_interval, 0)
        for flag in ("graph", "allow_unstable", "progress", "allow_under_resolved", "allow_long_run", "time_correction",
                     "start_correction"):
            validation.boolean(flag, getattr(self, flag))
        if kernel.support * self.h_ratio <= 1.0:
            raise ConfigError("h_ratio", f"{self.h_ratio} gives the {kernel.name} kernel a support of "
                              f"{kernel.support * self.h_ratio:.3g} dx, which reaches no neighbour; "
                              f"need h_ratio > {1.0 / kernel.support:.3g}")
        validation.choice("correction", self.correction, accuracy.CORRECTIONS)
        validation.choice("formulation", self.formulation, accuracy.FORMULATIONS)
        validation.non_negative("diffusion", self.diffusion)
        validation.choice("diffusion_form", self.diffusion_form, accuracy.DIFFUSION_FORMS)
        accuracy.check_supported(self)
        high_order.check_config(self)
        limit = cfl_limit(kernel, self.h_ratio, 1, self.correction, self.diffusion, self.diffusion_form, self.order,
                          self.time_correction)
        if self.cfl > limit and not self.allow_unstable and self.diffusion > 0.0:
            plain = max_stable_cfl(kernel, self.h_ratio, 1, self.correction, 0.0, self.diffusion_form)
            if self.cfl <= plain:  # the diffusion, not the time step, is what is too large
                lo = allowed_diffusion(kernel, self.h_ratio, self.cfl, 1, self.correction, self.diffusion_form,
                                       self.diffusion)
                raise ConfigError("diffusion", f"{self.diffusion:g} ({self.diffusion_form}) lowers the leapfrog "
                                  f"stability limit to cfl <= {limit:.4g} (from {plain:.4g} without diffusion), below "
                                  f"this run's cfl {self.cfl:g}; allowed at cfl {self.cfl:g}: "
                                  f"0 <= diffusion <= {lo:.4g}")
        if self.cfl > limit and not self.allow_unstable:
            options = "" if accuracy.is_plain(self) else (f" with correction {self.correction} and diffusion "
                                                          f"{self.diffusion:g} ({self.diffusion_form})")
            options += (f" at order {self.order}" + ("" if self.time_correction else " without time correction")
                        if self.order != 2 else "")
            raise ConfigError("cfl", f"{self.cfl} exceeds the leapfrog stability limit {limit:.4g} of the "
                              f"{kernel.name} kernel at h_ratio {self.h_ratio}{options}; "
                              f"allowed: 0 < cfl <= {limit:.4g}")
        resolve_device(self.device)
        return self

    def as_dict(self) -> dict:
        """Plain dict for metrics.json."""
        return asdict(self)


def resolve_device(name: str):
    """The Warp device called ``name``; ConfigError naming ``device`` if absent."""
    if not isinstance(name, str):
        raise ConfigError("device", f"must be a device name such as cpu or cuda:0, got {name!r}")
    if name.startswith("cuda") and not wp.is_cuda_available():
        # asking Warp for a CUDA device here makes its native library print raw driver errors
        raise ConfigError("device", f"{name!r} is not available here: no CUDA driver or GPU found; available: cpu")
    try:
        return wp.get_device(name)
    except Exception:
        available = ", ".join(str(d) for d in wp.get_devices())
        raise ConfigError("device", f"{name!r} is not available here; available: {available}") from None


@dataclass
class Medium:
    """The resting fluid.

    Attributes:
        c0: sound speed, m/s.
        rho0: rest density, kg/m^3.
    """

    c0: float = 340.0
    rho0: float = 1.0

    def validate(self) -> "Medium":
        validation.positive("c0", self.c0)
        validation.positive("rho0", self.rho0)
        return self


def check_config(config: SolverConfig, dim: int) -> float:
    """Validate ``config`` for a d-dimensional run; returns the lattice CFL limit. ConfigError otherwise."""
    validation.instance("config", config, SolverConfig)
    dataclasses.replace(config, allow_unstable=True).validate()  # every 1D check but its CFL limit
    if config.structure == "band" and dim != 1:
        raise ConfigError("structure", f"band holds d = 1 rows (particles sorted along x); in {dim}D use auto, "
                          "lattice or csr")
    if config.structure == "lattice" and config.search != "hashgrid":
        raise ConfigError("search", f"{config.search}: the lattice finds its neighbours at fixed offsets and "
                          "searches nothing; a search needs structure csr (or auto)")
    if config.update != "once" and config.structure != "auto":
        raise ConfigError("update", f"every_step searches the neighbours in every rate call (the search "
                          f"structure, chosen by structure auto); {config.structure} stores those found once: "
                          f"use structure auto with update every_step, or update once")
    kernel = get_kernel(config.kernel)
    h, corr, delta, form = config.h_ratio, config.correction, config.diffusion, config.diffusion_form
    limit = cfl_limit(kernel, h, dim, corr, delta, form, config.order, config.time_correction)
    if config.cfl > limit and not config.allow_unstable:
        plain = max_stable_cfl(kernel, h, dim, corr, 0.0, form) if delta > 0.0 else limit
        if config.cfl <= plain:  # the diffusion, not the time step, is what is too large
            lo = allowed_diffusion(kernel, h, config.cfl, dim, corr, form, delta)
            raise ConfigError("diffusion", f"{delta:g} ({form}) lowers the leapfrog stability limit in {dim}D to "
                              f"cfl <= {limit:.4g} (from {plain:.4g} without diffusion), below this run's cfl "
                              f"{config.cfl:g}; allowed at cfl {config.cfl:g}: 0 <= diffusion <= {lo:.4g}")
        options = f"correction {corr}" + (f", diffusion {delta:g} ({form})" if delta > 0.0 else "")
        options += (f", order {config.order}" + ("" if config.time_correction else " without time correction")
                    if config.order != 2 else "")
        raise ConfigError("cfl", f"{config.cfl} exceeds the leapfrog stability limit {limit:.4g} of the "
                          f"{kernel.name} kernel at h_ratio {h} in {dim}D ({options}); allowed: 0 < cfl <= {limit:.4g}")
    return limit
