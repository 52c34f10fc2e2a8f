"""Design-study files (TOML): the base model, the parameters that vary and how, the
sampler, what to record and the target bands; and the variant table they define.

Every field is documented in docs/study.md. Parameters are named by the sensitivity
layer's names and glob patterns (``hardpoints.*_inner.*``, ``bushings.*.k_trans.*``,
``spring.rate``, ``bushings.<name>.orientation_zyx.z``, ``wheel.radius``); values, ranges,
tolerances and levels are in the parameter's engineering unit (mm, deg, N/mm, N*mm/rad)
or relative to its nominal value. Every sampler is seeded: one file gives one table.
"""

from __future__ import annotations

import fnmatch
import hashlib
import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .errors import ModelFileError

SAMPLERS = ("monte_carlo", "latin_hypercube", "sobol", "full_factorial")
DISTRIBUTIONS = ("uniform", "normal", "discrete")
#: per-variant tests a study may record (corner tests of kcsusp.rig; "compliance" = the
#: compliance metrics at the design load, always computed)
STUDY_TESTS = ("compliance", "bounce", "steer", "lateral", "braking", "traction", "aligning")
MODES = ("kinematic", "compliant")


@dataclass(frozen=True)
class Distribution:
    """How one parameter varies around its nominal value ``nominal`` [its unit].

    ``uniform``: on ``[low, high]``. ``normal``: mean ``nominal + shift``, standard deviation
    ``sigma``; with ``truncate`` cut at ``[low, high]`` (the tolerance band). ``discrete``:
    equally likely ``levels``."""

    kind: str
    nominal: float
    low: float = math.nan
    high: float = math.nan
    sigma: float = math.nan
    truncate: bool = False
    levels: tuple = ()

    def ppf(self, u: np.ndarray) -> np.ndarray:
        """Values [unit] at probabilities ``u`` in [0, 1) (the inverse CDF)."""
        u = np.asarray(u, float)
        if self.kind == "uniform":
            return self.low + u * (self.high - self.low)
        if self.kind == "normal":
            from scipy import stats

            mean = 0.5 * (self.low + self.high)
            if self.truncate:
                a, b = (self.low - mean) / self.sigma, (self.high - mean) / self.sigma
                return stats.truncnorm.ppf(u, a, b, loc=mean, scale=self.sigma)
            return stats.norm.ppf(np.clip(u, 1e-12, 1 - 1e-12), loc=mean, scale=self.sigma)
        levels = np.array(self.levels, float)
        return levels[np.minimum((u * len(levels)).astype(int), len(levels) - 1)]

    def grid(self, n: int) -> np.ndarray:
        """The full-factorial levels: a discrete parameter's levels; ``n`` evenly spaced
        values over a uniform range (both ends included); ``n`` normal quantiles at
        ``(i + 1/2) / n``."""
        if self.kind == "discrete":
            return np.array(self.levels, float)
        if self.kind == "uniform":
            return np.linspace(self.low, self.high, n)
        return self.ppf((np.arange(n) + 0.5) / n)

    @property
    def variance(self) -> float:
        """Variance [unit^2] of the distribution (for the linear variance estimate)."""
        if self.kind == "uniform":
            return (self.high - self.low) ** 2 / 12.0
        if self.kind == "normal":
            if not self.truncate:
                return self.sigma ** 2
            from scipy import stats

            mean = 0.5 * (self.low + self.high)
            a, b = (self.low - mean) / self.sigma, (self.high - mean) / self.sigma
            return float(stats.truncnorm.var(a, b, scale=self.sigma))
        return float(np.var(np.array(self.levels, float)))


@dataclass(frozen=True)
class StudyParameter:
    name: str  # a sensitivity-layer parameter name
    unit: str
    distribution: Distribution


@dataclass(frozen=True)
class TargetBand:
    """A band ``[low, high]`` [the metric's unit] a recorded metric should stay inside."""

    column: str
    low: float
    high: float


@dataclass(frozen=True)
class Study:
    """A parsed study file. ``model`` is the hardpoint file's path; ``spec`` its spec."""

    name: str
    model: str
    spec: object = field(repr=False)
    parameters: tuple
    sampler: str
    n: int
    seed: int
    levels: int
    scramble: bool
    modes: tuple
    tests: tuple
    metrics: tuple  # fnmatch patterns over metric names (without the mode)
    targets: tuple
    chunk: int
    small_signal_check: int
    source: str | None = None
    raw: dict = field(default_factory=dict, repr=False)

    def digest(self) -> str:
        """A fingerprint of everything that fixes the variant table and its columns (the study
        file's content and the model file's): a resumed study must match it."""
        h = hashlib.sha256(json.dumps(self.raw, sort_keys=True, default=str).encode())
        h.update(json.dumps(_spec_numbers(self.spec), sort_keys=True).encode())
        return h.hexdigest()[:16]

    def samples(self) -> np.ndarray:
        """The variant table [n_variants, n_parameters] in the parameters' units."""
        d = len(self.parameters)
        if self.sampler == "full_factorial":
            grids = [p.distribution.grid(self.levels) for p in self.parameters]
            mesh = np.meshgrid(*grids, indexing="ij")
            return np.column_stack([m.ravel() for m in mesh]) if d else np.zeros((1, 0))
        from scipy.stats import qmc

        rng = np.random.default_rng(self.seed)
        if self.sampler == "monte_carlo":
            u = rng.random((self.n, d))
        elif self.sampler == "latin_hypercube":
            u = qmc.LatinHypercube(d=d, seed=rng).random(self.n)
        else:
            import warnings

            with warnings.catch_warnings():  # the balance warning for n != 2^m: docs/study.md says so
                warnings.simplefilter("ignore")
                u = qmc.Sobol(d=d, scramble=self.scramble, seed=rng).random(self.n)
        return np.column_stack([p.distribution.ppf(u[:, j]) for j, p in enumerate(self.parameters)]) \
            if d else np.zeros((self.n, 0))


def _spec_numbers(spec) -> dict:
    return {"hardpoints": {k: v.tolist() for k, v in spec.hardpoints.items()},
            "bushings": {k: [b.k_trans.tolist(), b.k_rot.tolist(), b.rotation.tolist()] for k, b in spec.bushings.items()},
            "spring": [spec.spring.rate, spec.spring.design_load, spec.spring.free_length, spec.spring.preload],
            "wheel": [spec.wheel.radius, spec.wheel.toe, spec.wheel.camber, spec.wheel.tyre_rate],
            "template": spec.template, "side": spec.side}


def load_study(path, *, parameters=None) -> Study:
    """Read a study file (TOML; docs/study.md). ``parameters``: the model's parameter list
    (:func:`kcsusp.variants.parameters`), computed from the model when not given."""
    from .spec import read_toml  # bounded, UTF-8, one-line errors naming the file

    path = Path(path)
    return study_from_dict(read_toml(path), source=str(path), base_dir=path.parent, parameters=parameters)


def _num(v, where, src):
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(float(v)):
        raise ModelFileError(f"{where} must be a finite number, got {v!r}", source=src)
    return float(v)


def _int(v, where, src, lo=1):
    if isinstance(v, bool) or not isinstance(v, int) or v < lo:
        raise ModelFileError(f"{where} must be an integer >= {lo}, got {v!r}", source=src)
    return int(v)


def _keys(table, known, where, src):
    if not isinstance(table, dict):
        raise ModelFileError(f"{where} must be a table", source=src)
    for k in table:
        if k not in known:
            raise ModelFileError(f"{where}: unknown key '{k}' (known: {', '.join(known)})", source=src)


def study_from_dict(raw: dict, *, source=None, base_dir=".", parameters=None) -> Study:
    _keys(raw, ("study", "sampler", "parameter", "record", "target", "small_signal"), "the study file", source)
    st = raw.get("study", {})
    _keys(st, ("name", "model", "side", "chunk"), "[study]", source)
    if not isinstance(st.get("model"), str):
        raise ModelFileError("[study].model (the hardpoint file, relative to the study file) is missing", source=source)
    model = Path(st["model"])
    if not model.is_absolute():
        model = Path(base_dir) / model
    if model.suffix.lower() != ".toml":
        raise ModelFileError(f"[study].model must be a hardpoint file (.toml), got '{st['model']}'", source=source)
    from .spec import load_spec

    spec = load_spec(model, side=st.get("side"))
    if parameters is None:
        from .study_model import VariantModel

        parameters = VariantModel.model_parameters(spec)
    by_name = {p.name: p for p in parameters}

    sm = raw.get("sampler", {})
    _keys(sm, ("method", "n", "seed", "levels", "scramble"), "[sampler]", source)
    method = sm.get("method", "monte_carlo")
    if method not in SAMPLERS:
        raise ModelFileError(f"[sampler].method must be one of {', '.join(SAMPLERS)}, got {method!r}", source=source)
    n = _int(sm.get("n", 100), "[sampler].n", source) if method != "full_factorial" else 0
    seed = _int(sm.get("seed", 0), "[sampler].seed", source, lo=0)
    levels = _int(sm.get("levels", 3), "[sampler].levels", source, lo=2)
    scramble = sm.get("scramble", True)
    if not isinstance(scramble, bool):
        raise ModelFileError("[sampler].scramble must be true or false", source=source)

    items = raw.get("parameter", [])
    if not isinstance(items, list) or not items:
        raise ModelFileError("no [[parameter]] entries: name the parameters that vary", source=source)
    chosen = {}
    for k, item in enumerate(items, 1):
        _keys(item, ("name", "distribution", "range", "delta", "relative", "tolerance", "relative_tolerance",
                     "sigmas", "truncate", "levels", "offsets", "factors"), f"[[parameter]] {k}", source)
        pat = item.get("name")
        if not isinstance(pat, str):
            raise ModelFileError(f"[[parameter]] {k}: 'name' (a parameter name or glob pattern) is missing",
                                 source=source)
        matched = [p for name, p in by_name.items() if fnmatch.fnmatchcase(name, pat)]
        if not matched:
            raise ModelFileError(f"[[parameter]] '{pat}' matches no parameter of the model (names like "
                                 "hardpoints.<name>.x|y|z, bushings.<name>.k_trans|k_rot.x|y|z, "
                                 "bushings.<name>.orientation_zyx.z|y|x, spring.rate, wheel.radius)", source=source)
        for p in matched:
            if p.name in chosen:
                raise ModelFileError(f"parameter '{p.name}' is matched by two [[parameter]] entries "
                                     f"('{chosen[p.name][1]}' and '{pat}')", source=source)
            chosen[p.name] = (StudyParameter(p.name, p.unit, _distribution(item, p, pat, source)), pat)
    params = tuple(v[0] for v in chosen.values())

    rec = raw.get("record", {})
    _keys(rec, ("modes", "tests", "metrics"), "[record]", source)
    modes = tuple(rec.get("modes", ["compliant"]))
    bad = [m for m in modes if m not in MODES]
    if bad or not modes:
        raise ModelFileError(f"[record].modes must name kinematic and/or compliant, got {list(modes)}", source=source)
    tests = tuple(rec.get("tests", ["compliance"]))
    bad = [t for t in tests if t not in STUDY_TESTS]
    if bad:
        raise ModelFileError(f"[record].tests: unknown test(s) {bad} (known: {', '.join(STUDY_TESTS)})", source=source)
    metrics = rec.get("metrics", ["*"])
    if isinstance(metrics, str):
        metrics = [metrics]
    if not isinstance(metrics, list) or not all(isinstance(m, str) for m in metrics):
        raise ModelFileError("[record].metrics must be a list of metric names or glob patterns", source=source)

    targets = []
    for k, t in enumerate(raw.get("target", []), 1):
        _keys(t, ("metric", "mode", "band"), f"[[target]] {k}", source)
        if not isinstance(t.get("metric"), str):
            raise ModelFileError(f"[[target]] {k}: 'metric' is missing", source=source)
        mode = t.get("mode", modes[0])
        if mode not in modes:
            raise ModelFileError(f"[[target]] {k} ({t['metric']}): mode '{mode}' is not recorded "
                                 f"([record].modes = {list(modes)})", source=source)
        band = t.get("band")
        if not isinstance(band, list) or len(band) != 2:
            raise ModelFileError(f"[[target]] {k} ({t['metric']}): band must be [low, high]", source=source)
        lo, hi = _num(band[0], f"[[target]] {k} band", source), _num(band[1], f"[[target]] {k} band", source)
        if lo > hi:
            raise ModelFileError(f"[[target]] {k} ({t['metric']}): band low {lo} is above high {hi}", source=source)
        targets.append(TargetBand(f"{mode}.{t['metric']}", lo, hi))

    ss = raw.get("small_signal", {})
    _keys(ss, ("check",), "[small_signal]", source)
    check = _int(ss.get("check", 20), "[small_signal].check", source, lo=0)
    chunk = _int(st.get("chunk", 8), "[study].chunk", source)
    name = st.get("name", Path(source).stem if source else "study")
    return Study(str(name), str(model), spec, params, method, n, seed, levels, scramble, modes, tests,
                 tuple(metrics), tuple(targets), chunk, check, source, raw)


def _distribution(item, p, pat, src) -> Distribution:
    where = f"[[parameter]] '{pat}'"
    kind = item.get("distribution", "discrete" if any(k in item for k in ("levels", "offsets", "factors"))
                    else "uniform")
    if kind not in DISTRIBUTIONS:
        raise ModelFileError(f"{where}: distribution must be one of {', '.join(DISTRIBUTIONS)}, got {kind!r}",
                             source=src)
    x0 = p.value
    given = [k for k in ("range", "delta", "relative", "tolerance", "relative_tolerance", "levels", "offsets",
                         "factors") if k in item]

    def pair(key):
        v = item[key]
        if not isinstance(v, list) or len(v) != 2:
            raise ModelFileError(f"{where}: {key} must be [low, high]", source=src)
        lo, hi = _num(v[0], f"{where} {key}", src), _num(v[1], f"{where} {key}", src)
        if lo >= hi:
            raise ModelFileError(f"{where}: {key} low {lo} must be below high {hi}", source=src)
        return lo, hi

    if kind == "uniform":
        keys = [k for k in given if k in ("range", "delta", "relative")]
        if len(keys) != 1 or len(given) != 1:
            raise ModelFileError(f"{where}: a uniform distribution takes exactly one of range = [low, high] "
                                 f"[{p.unit}], delta = [low, high] [{p.unit}, added to the nominal] or relative = "
                                 "[low, high] [fraction of the nominal]", source=src)
        lo, hi = pair(keys[0])
        if keys[0] == "delta":
            lo, hi = x0 + lo, x0 + hi
        elif keys[0] == "relative":
            lo, hi = sorted((x0 * (1 + lo), x0 * (1 + hi)))
        out = Distribution("uniform", x0, low=lo, high=hi)
    elif kind == "normal":
        keys = [k for k in given if k in ("tolerance", "relative_tolerance")]
        if len(keys) != 1 or len(given) != 1:
            raise ModelFileError(f"{where}: a normal distribution takes exactly one of tolerance [{p.unit}] or "
                                 "relative_tolerance [fraction of the nominal]: the half-width of the band that "
                                 "holds 'sigmas' standard deviations", source=src)
        tol = _num(item[keys[0]], f"{where} {keys[0]}", src)
        tol = tol * abs(x0) if keys[0] == "relative_tolerance" else tol
        if not tol > 0:
            raise ModelFileError(f"{where}: the tolerance must be positive", source=src)
        sigmas = _num(item.get("sigmas", 3.0), f"{where} sigmas", src)
        if not sigmas > 0:
            raise ModelFileError(f"{where}: sigmas must be positive", source=src)
        truncate = item.get("truncate", False)
        if not isinstance(truncate, bool):
            raise ModelFileError(f"{where}: truncate must be true or false", source=src)
        out = Distribution("normal", x0, low=x0 - tol, high=x0 + tol, sigma=tol / sigmas, truncate=truncate)
    else:
        keys = [k for k in given if k in ("levels", "offsets", "factors")]
        if len(keys) != 1 or len(given) != 1:
            raise ModelFileError(f"{where}: a discrete distribution takes exactly one of levels [{p.unit}], "
                                 f"offsets [{p.unit}, added to the nominal] or factors [times the nominal]",
                                 source=src)
        vals = item[keys[0]]
        if not isinstance(vals, list) or not vals:
            raise ModelFileError(f"{where}: {keys[0]} must be a non-empty list", source=src)
        vals = [_num(v, f"{where} {keys[0]}", src) for v in vals]
        if keys[0] == "offsets":
            vals = [x0 + v for v in vals]
        elif keys[0] == "factors":
            vals = [x0 * v for v in vals]
        out = Distribution("discrete", x0, low=min(vals), high=max(vals), levels=tuple(vals))
    if p.kind in ("bushings", "spring") and not out.low > 0 and out.kind != "normal":
        raise ModelFileError(f"{where}: {p.name} must stay positive, its range reaches {out.low:.6g} {p.unit}",
                             source=src)
    return out
