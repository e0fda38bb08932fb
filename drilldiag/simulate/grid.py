"""The flow path discretised into control volumes (nodes) joined by momentum faces.

Vertex-centred grid: each conduit of length L is split into ``cells`` equal pieces; its nodes sit at
both ends and between pieces (end nodes hold half a piece of volume). The drillstring runs from the pump
(node 0, p_p) to the bit (node n, p_d); the bit face joins it to annulus node 0 at the bit; the annulus
runs to the choke (node n, p_c). Faces carry the flow; nodes carry the pressure.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from drilldiag.well import GRAVITY_M_S2, PA_PER_BAR, WellConfig


@dataclass(frozen=True)
class Grid:
    """Geometry of every node and face. Distances ``s`` are from the bit (annulus direction)."""

    cells: int
    node_volume_m3: np.ndarray
    node_bulk_modulus_bar: np.ndarray
    node_height_m: np.ndarray
    node_distance_m: np.ndarray
    face_up: np.ndarray
    face_down: np.ndarray
    face_length_m: np.ndarray
    face_area_m2: np.ndarray
    face_diameter_m: np.ndarray
    face_roughness_m: np.ndarray
    bit_face: int
    incidence: np.ndarray

    @property
    def n_nodes(self) -> int:
        return len(self.node_volume_m3)

    @property
    def n_faces(self) -> int:
        return len(self.face_up)

    def drill_node(self, k: int) -> int:
        return k

    def annulus_node(self, k: int) -> int:
        return self.cells + 1 + k

    def annulus_face(self, k: int) -> int:
        return self.bit_face + 1 + k

    @property
    def annulus_nodes(self) -> slice:
        return slice(self.cells + 1, 2 * self.cells + 2)

    @property
    def annulus_faces(self) -> slice:
        return slice(self.bit_face + 1, self.n_faces)

    @property
    def choke_node(self) -> int:
        return 2 * self.cells + 1

    @property
    def annulus_spacing_m(self) -> float:
        return float(self.node_distance_m[self.annulus_node(1)] - self.node_distance_m[self.annulus_node(0)])

    def hydrostatic_bar(self, density_kg_m3: np.ndarray | float) -> np.ndarray:
        """ρ g (h_up − h_down) for every face in bar (density per face)."""
        dh = self.node_height_m[self.face_up] - self.node_height_m[self.face_down]
        return np.asarray(density_kg_m3) * GRAVITY_M_S2 * dh / PA_PER_BAR


def annulus_height_m(well: WellConfig, distance_m: np.ndarray | float) -> np.ndarray:
    """Height of the annulus at a distance from the bit: linear between bit, sensors and choke."""
    s = [0.0, *well.annulus_sensor_positions_m, well.annulus.length_m]
    h = [well.height_bit_m, *well.annulus_sensor_heights_m, well.height_choke_m]
    return np.interp(distance_m, s, h)


def drillstring_height_m(well: WellConfig, distance_m: np.ndarray | float) -> np.ndarray:
    """Height of the drillstring, which lies beside the annulus: the annulus profile, tilted linearly so
    that it ends at the pump's height instead of the choke's."""
    tilt = (well.height_pump_m - well.height_choke_m) * np.asarray(distance_m) / well.drillstring.length_m
    return annulus_height_m(well, distance_m) + tilt


def build_grid(well: WellConfig, cells: int, bit_inertia_length_m: float) -> Grid:
    n = cells
    ds, an = well.drillstring, well.annulus
    half = np.ones(n + 1)
    half[[0, -1]] = 0.5
    d_dist = ds.length_m - np.arange(n + 1) * ds.length_m / n  # distance from the bit
    a_dist = np.arange(n + 1) * an.length_m / n
    volume = np.concatenate([half * ds.area_m2 * ds.length_m / n, half * an.area_m2 * an.length_m / n])
    modulus = np.concatenate([np.full(n + 1, ds.bulk_modulus_bar), np.full(n + 1, an.bulk_modulus_bar)])
    height = np.concatenate([drillstring_height_m(well, d_dist), annulus_height_m(well, a_dist)])
    # The bit node and the first annulus node sit on either side of the bit, at the bit's height.
    height[n] = height[n + 1] = well.height_bit_m
    up = np.concatenate([np.arange(n), [n], n + 1 + np.arange(n)])
    down = np.concatenate([np.arange(1, n + 1), [n + 1], n + 2 + np.arange(n)])
    length = np.concatenate(
        [np.full(n, ds.length_m / n), [bit_inertia_length_m], np.full(n, an.length_m / n)]
    )
    area = np.concatenate([np.full(n + 1, ds.area_m2), np.full(n, an.area_m2)])
    diameter = np.concatenate([np.full(n + 1, ds.hydraulic_diameter_m), np.full(n, an.hydraulic_diameter_m)])
    rough = np.concatenate([np.full(n + 1, ds.roughness_m), np.full(n, an.roughness_m)])
    incidence = np.zeros((2 * n + 2, 2 * n + 1))
    faces = np.arange(2 * n + 1)
    incidence[up, faces] = -1.0
    incidence[down, faces] = 1.0
    return Grid(
        cells=n,
        node_volume_m3=volume,
        node_bulk_modulus_bar=modulus,
        node_height_m=height,
        node_distance_m=np.concatenate([d_dist, a_dist]),
        face_up=up,
        face_down=down,
        face_length_m=length,
        face_area_m2=area,
        face_diameter_m=diameter,
        face_roughness_m=rough,
        bit_face=n,
        incidence=incidence,
    )
