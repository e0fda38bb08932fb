"""Well (or flow-loop) configuration: geometry, fluid, sensors and choke of eq. 2.

A well is described by a TOML file (see ``drilldiag/data/flow_loop.toml``, the paper's flow loop, which is
the default). :func:`load_well` reads and validates it; every error names the file, the key and the value.

Conventions: heights are true vertical heights (m, positive up); pressures in bar gauge; flows in L/min.
Annulus sensor positions are distances from the bit along the annulus, increasing toward the choke.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from drilldiag.errors import ConfigError
from drilldiag.tomlfile import parse_toml, read_toml

GRAVITY_M_S2 = 9.80665
PA_PER_BAR = 1.0e5
M3S_PER_LPM = 1.0 / 60000.0

DEFAULT_WELL = "flow_loop.toml"

#: (low, high) of values a well or flow loop can have, per key ending: a value outside is a unit slip
#: (diameters in mm, lengths in ft, density in g/cm³, ...) long before it is a well. Pipes from coiled
#: tubing (20 mm) to a 36" conductor (0.91 m); wells to 20 km; muds 500-2500 kg/m³ (oil-based light to
#: heavy barite); viscosities from a light brine to a thick mud; bulk moduli of liquids with pipe
#: compliance (0.1-10 GPa); nozzle areas of one small jet to a wide-open valve set.
PLAUSIBLE: dict[str, tuple[float, float, str]] = {
    "diameter_m": (0.02, 1.0, "m"),
    "length_m": (10.0, 20_000.0, "m"),
    "density_kg_m3": (500.0, 2500.0, "kg/m³"),
    "viscosity_pa_s": (1e-4, 1.0, "Pa·s"),
    "bulk_modulus_bar": (1e3, 1e5, "bar"),
    "roughness_m": (0.0, 0.01, "m"),
    "nozzle_area_m2": (1e-5, 1e-2, "m²"),
    "discharge_coefficient": (0.5, 1.0, ""),
}


@dataclass(frozen=True)
class Conduit:
    """One flow path (drillstring or annulus): length, flow area, hydraulic diameter, bulk modulus."""

    length_m: float
    area_m2: float
    hydraulic_diameter_m: float
    roughness_m: float
    bulk_modulus_bar: float

    @property
    def volume_m3(self) -> float:
        """Control volume V_d or V_a of eq. 2a-2b."""
        return self.length_m * self.area_m2


@dataclass(frozen=True)
class Choke:
    """Choke characteristic g_c(u_c) of eq. 2e as a monotone table, interpolated linearly."""

    opening_pct: tuple[float, ...]
    coefficient_lpm_per_sqrt_bar: tuple[float, ...]
    downstream_pressure_bar: float

    def coefficient(self, opening_pct: np.ndarray | float) -> np.ndarray:
        """g_c(u_c) in L/min per sqrt(bar); openings outside the table are clipped to 0-100 %."""
        return np.interp(opening_pct, self.opening_pct, self.coefficient_lpm_per_sqrt_bar)

    def opening_for(self, coefficient: np.ndarray | float) -> np.ndarray:
        """Inverse of :meth:`coefficient` on its strictly increasing part (used by the choke controller)."""
        g = np.asarray(self.coefficient_lpm_per_sqrt_bar)
        u = np.asarray(self.opening_pct)
        keep = np.concatenate([[True], np.diff(g) > 0])
        return np.interp(coefficient, g[keep], u[keep])

    def flow_lpm(self, p_c_bar: np.ndarray | float, opening_pct: np.ndarray | float) -> np.ndarray:
        """q_c(p_c, u_c) = sgn(p_c - p_c0) g_c(u_c) sqrt|p_c - p_c0| (eq. 2e with θ_c = 1)."""
        dp = np.asarray(p_c_bar, dtype=float) - self.downstream_pressure_bar
        return np.sign(dp) * self.coefficient(opening_pct) * np.sqrt(np.abs(dp))


@dataclass(frozen=True)
class Bit:
    """Bit nozzles as one equivalent orifice: Δp = ρ q² / (2 C_d² A²)."""

    nozzle_area_m2: float
    discharge_coefficient: float


@dataclass(frozen=True)
class WellConfig:
    """Everything eq. 2 and the flow-loop simulator need to know about the well.

    ``annulus_sensor_positions_m[i]`` is the distance of p_a,i+1 from the bit; the choke (p_c) is at
    ``annulus.length_m``. Position j (1..N) is the segment between p_a,j and p_a,j+1, p_a,N+1 := p_c.
    """

    name: str
    source: str
    fluid_density_kg_m3: float
    fluid_viscosity_pa_s: float
    drillstring: Conduit
    annulus: Conduit
    bit: Bit
    choke: Choke
    height_pump_m: float
    height_bit_m: float
    height_choke_m: float
    annulus_sensor_positions_m: tuple[float, ...]
    annulus_sensor_heights_m: tuple[float, ...]
    inertia_kg_m4: float

    @property
    def n_annulus(self) -> int:
        """N, the number of annulus pressure sensors p_a1..p_aN (and of annulus segments)."""
        return len(self.annulus_sensor_positions_m)

    @property
    def segment_bounds_m(self) -> tuple[tuple[float, float], ...]:
        """(start, end) distance from the bit of each annulus segment 1..N."""
        edges = (*self.annulus_sensor_positions_m, self.annulus.length_m)
        return tuple(itertools.pairwise(edges))

    def hydrostatic_bar(self, height_from_m: float, height_to_m: float) -> float:
        """ρ g (h_from − h_to) in bar: the pressure gained by flowing from height_from down to height_to."""
        return self.fluid_density_kg_m3 * GRAVITY_M_S2 * (height_from_m - height_to_m) / PA_PER_BAR

    @property
    def G_d_bar(self) -> float:
        """G_d of eq. 2f: hydrostatic gain from the pump sensor to the bit."""
        return self.hydrostatic_bar(self.height_pump_m, self.height_bit_m)

    @property
    def G_a_bar(self) -> float:
        """G_a of eq. 2h: hydrostatic difference p_a1 − p_c at rest (from the bit without annulus sensors)."""
        return self.hydrostatic_bar(self.height_choke_m, self.first_annulus_height_m)

    @property
    def first_annulus_position_m(self) -> float:
        """Where the annulus friction θ_a starts: p_a1's distance from the bit, else the bit itself."""
        return self.annulus_sensor_positions_m[0] if self.n_annulus else 0.0

    @property
    def first_annulus_height_m(self) -> float:
        return self.annulus_sensor_heights_m[0] if self.n_annulus else self.height_bit_m

    @property
    def G_ai_bar(self) -> tuple[float, ...]:
        """G_a,i of eq. 2i: hydrostatic difference p_a,i − p_a,i+1 at rest, i = 1..N."""
        heights = (*self.annulus_sensor_heights_m, self.height_choke_m)
        return tuple(self.hydrostatic_bar(heights[i + 1], heights[i]) for i in range(self.n_annulus))


def load_well(path: str | Path | None = None) -> WellConfig:
    """Read and validate a well TOML file; ``None`` gives the bundled flow loop."""
    if path is None:
        ref = resources.files("drilldiag").joinpath("data", DEFAULT_WELL)
        source = f"<bundled {DEFAULT_WELL}>"
        return _build(parse_toml(ref.read_text(encoding="utf-8"), source, "well file"), source)
    return _build(read_toml(path, "well file"), str(path))


class _Reader:
    """Typed access to a TOML table with errors that name file and key."""

    def __init__(self, raw: dict[str, Any], source: str) -> None:
        self.raw, self.source = raw, source

    def _get(self, key: str) -> Any:
        node: Any = self.raw
        for part in key.split("."):
            if not isinstance(node, dict) or part not in node:
                raise ConfigError(f"{self.source}: missing key '{key}'")
            node = node[part]
        return node

    def number(self, key: str, *, positive: bool = False, nonnegative: bool = False) -> float:
        value = self._get(key)
        if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
            raise ConfigError(f"{self.source}: key '{key}' must be a finite number, got {value!r}")
        if positive and value <= 0:
            raise ConfigError(f"{self.source}: key '{key}' must be positive, got {value!r}")
        if nonnegative and value < 0:
            raise ConfigError(f"{self.source}: key '{key}' must not be negative, got {value!r}")
        _check_plausible(key, float(value), self.source)
        return float(value)

    def numbers(self, key: str, *, may_be_empty: bool = False) -> tuple[float, ...]:
        value = self._get(key)
        if not isinstance(value, list) or not (value or may_be_empty):
            raise ConfigError(
                f"{self.source}: key '{key}' must be a non-empty list of numbers, got {value!r}"
            )
        for item in value:
            if isinstance(item, bool) or not isinstance(item, int | float) or not math.isfinite(item):
                raise ConfigError(f"{self.source}: key '{key}' holds {item!r}, which is not a finite number")
        return tuple(float(v) for v in value)

    def optional_number(self, key: str) -> float | None:
        try:
            self._get(key)
        except ConfigError:
            return None
        return self.number(key, positive=True)


def _check_plausible(key: str, value: float, source: str) -> None:
    """A value no well has (a pipe-in-hole annulus may have inner diameter 0: a plain pipe) is refused."""
    ending = next((e for e in PLAUSIBLE if key.endswith(e)), None)
    if ending is None or (key == "annulus.inner_diameter_m" and value == 0.0):
        return
    low, high, unit = PLAUSIBLE[ending]
    if not low <= value <= high:
        raise ConfigError(
            f"{source}: the well is implausible: key '{key}' = {value:g} lies outside "
            f"{f'{low:g}-{high:g} {unit}'.strip()} for any well or flow loop; the unit is in the key's name "
            "(a diameter in mm, a length in ft or a density in g/cm³ would do this)"
        )


def _conduit(r: _Reader, table: str, area: float, diameter: float) -> Conduit:
    return Conduit(
        length_m=r.number(f"{table}.length_m", positive=True),
        area_m2=area,
        hydraulic_diameter_m=diameter,
        roughness_m=r.number(f"{table}.roughness_m", nonnegative=True),
        bulk_modulus_bar=r.number(f"{table}.bulk_modulus_bar", positive=True),
    )


def _build(raw: dict[str, Any], source: str) -> WellConfig:
    r = _Reader(raw, source)
    name = raw.get("name", Path(source).stem)
    if not isinstance(name, str):
        raise ConfigError(f"{source}: key 'name' must be text, got {name!r}")

    d_id = r.number("drillstring.inner_diameter_m", positive=True)
    drillstring = _conduit(r, "drillstring", math.pi / 4 * d_id**2, d_id)
    a_od = r.number("annulus.outer_diameter_m", positive=True)
    a_id = r.number("annulus.inner_diameter_m", nonnegative=True)
    if a_id >= a_od:
        raise ConfigError(
            f"{source}: key 'annulus.inner_diameter_m' ({a_id}) must be smaller than "
            f"'annulus.outer_diameter_m' ({a_od})"
        )
    annulus = _conduit(r, "annulus", math.pi / 4 * (a_od**2 - a_id**2), a_od - a_id)

    # The annulus sensors that exist (an empty list for a rig without downhole annulus pressure).
    positions = r.numbers("annulus_sensors.positions_m", may_be_empty=True)
    heights = r.numbers("annulus_sensors.heights_m", may_be_empty=True)
    if len(heights) != len(positions):
        raise ConfigError(
            f"{source}: 'annulus_sensors.heights_m' has {len(heights)} values but "
            f"'annulus_sensors.positions_m' has {len(positions)}"
        )
    if (positions and positions[0] < 0) or any(b <= a for a, b in itertools.pairwise(positions)):
        raise ConfigError(
            f"{source}: 'annulus_sensors.positions_m' must start at or after the bit (>= 0) and strictly "
            f"increase, got {list(positions)}"
        )
    if positions and positions[-1] >= annulus.length_m:
        raise ConfigError(
            f"{source}: last annulus sensor at {positions[-1]} m is not before the choke at "
            f"annulus.length_m = {annulus.length_m} m"
        )

    opening = r.numbers("choke.opening_pct")
    coeff = r.numbers("choke.coefficient_lpm_per_sqrt_bar")
    if len(opening) != len(coeff) or len(opening) < 2:
        raise ConfigError(
            f"{source}: 'choke.opening_pct' and 'choke.coefficient_lpm_per_sqrt_bar' need the same length "
            f"(at least 2), got {len(opening)} and {len(coeff)}"
        )
    if opening[0] < 0 or opening[-1] > 100 or any(b <= a for a, b in itertools.pairwise(opening)):
        raise ConfigError(
            f"{source}: 'choke.opening_pct' must strictly increase within 0-100 %, got {list(opening)}"
        )
    if coeff[0] < 0 or any(b < a for a, b in itertools.pairwise(coeff)) or coeff[-1] <= 0:
        raise ConfigError(
            f"{source}: 'choke.coefficient_lpm_per_sqrt_bar' must be non-negative and non-decreasing "
            f"with opening (a monotone choke), got {list(coeff)}"
        )
    choke = Choke(opening, coeff, r.number("choke.downstream_pressure_bar"))

    bit = Bit(
        nozzle_area_m2=r.number("bit.nozzle_area_m2", positive=True),
        discharge_coefficient=r.number("bit.discharge_coefficient", positive=True),
    )
    rho = r.number("fluid.density_kg_m3", positive=True)
    inertia = r.optional_number("inertia.M_kg_m4")
    if inertia is None:
        inertia = rho * (drillstring.length_m / drillstring.area_m2 + annulus.length_m / annulus.area_m2)

    return WellConfig(
        name=name,
        source=source,
        fluid_density_kg_m3=rho,
        fluid_viscosity_pa_s=r.number("fluid.viscosity_pa_s", positive=True),
        drillstring=drillstring,
        annulus=annulus,
        bit=bit,
        choke=choke,
        height_pump_m=r.number("heights.pump_m"),
        height_bit_m=r.number("heights.bit_m"),
        height_choke_m=r.number("heights.choke_m"),
        annulus_sensor_positions_m=positions,
        annulus_sensor_heights_m=heights,
        inertia_kg_m4=inertia,
    )
