"""Scene geometry of the explorer: the tyre's surface triangle mesh from the FE node lattice, and
its display in viser (colour bands, road, contact patch, rim).

Geometry only, no physics: node displacements come from the solver, this module maps them onto
surface vertices. The 2D ring is extruded in z over ±width/2 from its outer (tread) and inner node
layers (``mesh.grid[J, K]``); the 3D torus shows its outer wall surface ``grid[:, :, -1]`` and a
rim between the two clamped edges; an imported mesh (``kind = "mesh"``) shows the outer boundary
of its volume mesh (:mod:`tyremodal.solver.interop.mesh_surface`: every boundary face's 9 nodes
as 8 triangles, normals outward) and a rim along its clamped nodes.

viser's ``add_mesh_simple`` takes one colour per mesh, so "colour by displacement magnitude" is
drawn as a banded contour plot: the faces are sorted into ``n_bands`` meshes by the magnitude at
their vertices, each mesh in its colour of the map; a frame updates each band's vertices (and, when
colouring by the instantaneous magnitude, its faces).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from tyremodal.solver.presets import RingPreset
from tyremodal.solver.rolling.speed import tread_radius

__all__ = [
    "ContactGeometry",
    "TyreSurface",
    "band_colours",
    "band_meshes",
    "mesh_surface",
    "preset_mesh",
    "ring_surface",
    "surface_for",
    "torus_surface",
]


@dataclass(frozen=True, eq=False)
class TyreSurface:
    """A surface triangle mesh whose vertices ride on FE nodes.

    Attributes
    ----------
    kind : str
        "ring", "torus" or "mesh".
    nodes : ndarray of int, (ns,)
        The FE nodes the surface uses (unique).
    node_of_vertex : ndarray of int, (V,)
        Index into ``nodes`` of each vertex.
    reference : ndarray, (V, 3)
        Vertex positions of the undeformed tyre (m).
    faces : ndarray of int, (F, 3)
        Triangles, outward normals.
    dim : int
        Dimension of the FE model (2: in-plane ring, displacement z = 0).
    radius : float
        Mean tread radius (m).
    width : float
        Axial extent of the tyre (m).
    rim_vertices, rim_faces : ndarray
        A static rim / hub mesh (m).
    node_reference : ndarray, (ns, 3)
        Reference positions of the surface nodes (m).
    spoke_nodes, spoke_anchors : ndarray
        Foundation springs drawn from rim points ``spoke_anchors`` (k, 3) to the surface nodes
        ``spoke_nodes`` (indices into ``nodes``) (ring only).
    """

    kind: str
    nodes: np.ndarray
    node_of_vertex: np.ndarray
    reference: np.ndarray
    faces: np.ndarray
    dim: int
    radius: float
    width: float
    node_reference: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    rim_vertices: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    rim_faces: np.ndarray = field(default_factory=lambda: np.zeros((0, 3), dtype=np.int64))
    spoke_nodes: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    spoke_anchors: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))

    @property
    def nvertices(self) -> int:
        return self.reference.shape[0]

    def node_rows(self, node_vectors: np.ndarray) -> np.ndarray:
        """Per-node vectors of the whole model (nnodes, dim) -> the surface nodes' (ns, 3)."""
        sub = np.asarray(node_vectors)[self.nodes]
        if sub.shape[1] == 3:
            return sub
        out = np.zeros((sub.shape[0], 3), dtype=sub.dtype)
        out[:, : sub.shape[1]] = sub
        return out

    def vertex_field(self, node_field: np.ndarray) -> np.ndarray:
        """A field on the surface nodes (ns, ...) mapped onto the vertices (V, ...)."""
        return np.asarray(node_field)[self.node_of_vertex]

    def positions(self, node_displacement: np.ndarray | None = None) -> np.ndarray:
        """Vertex positions for a displacement of the surface nodes (ns, 3) (m)."""
        if node_displacement is None:
            return self.reference.copy()
        return self.reference + self.vertex_field(node_displacement)

    def trimesh(self, node_displacement: np.ndarray | None = None) -> trimesh.Trimesh:
        import trimesh  # lazily: its import costs ~0.5 s CPU, the rerun recording needs none

        return trimesh.Trimesh(self.positions(node_displacement), self.faces, process=False)


def _strip(a: np.ndarray, b: np.ndarray, periodic: bool = True) -> np.ndarray:
    """Triangles between two rails of vertex indices a[j], b[j] (quads split in two)."""
    n = a.size
    j = np.arange(n if periodic else n - 1)
    jn = (j + 1) % n
    return np.concatenate(
        [np.stack([a[j], a[jn], b[jn]], 1), np.stack([a[j], b[jn], b[j]], 1)], axis=0
    )


def _orient(vertices: np.ndarray, faces: np.ndarray, outward: np.ndarray) -> np.ndarray:
    """Flip the strip's triangles if their normals point against ``outward`` (per face)."""
    t = np.asarray(vertices, dtype=float)[faces]
    normals = np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0])  # trimesh's face normals, unscaled
    normals /= np.maximum(np.linalg.norm(normals, axis=1, keepdims=True), 1e-300)
    if np.einsum("ij,ij->i", normals, outward).mean() < 0:
        return faces[:, ::-1].copy()
    return faces


class _Builder:
    """Collects vertices (each tied to an FE node and an offset) and oriented strips."""

    def __init__(self, coords3: np.ndarray):
        self.coords3 = coords3
        self.nodes: list[np.ndarray] = []
        self.pos: list[np.ndarray] = []
        self.faces: list[np.ndarray] = []
        self.count = 0

    def rail(self, nodes: np.ndarray, offset: np.ndarray) -> np.ndarray:
        idx = np.arange(self.count, self.count + nodes.size)
        self.nodes.append(nodes)
        self.pos.append(self.coords3[nodes] + offset)
        self.count += nodes.size
        return idx

    def strip(self, a, b, outward_fn, periodic=True) -> None:
        verts = np.concatenate(self.pos)
        f = _strip(a, b, periodic)
        centre = verts[f].mean(axis=1)
        self.faces.append(_orient(verts, f, outward_fn(centre)))

    def build(self):
        nodes = np.concatenate(self.nodes)
        uniq, inv = np.unique(nodes, return_inverse=True)
        return uniq, inv, np.concatenate(self.pos), np.concatenate(self.faces)


def _pad3(coords: np.ndarray) -> np.ndarray:
    if coords.shape[1] == 3:
        return coords.astype(float)
    return np.column_stack([coords, np.zeros(coords.shape[0])])


def _disk(radius: float, z: float, n: int = 72) -> tuple[np.ndarray, np.ndarray]:
    a = np.linspace(0, 2 * np.pi, n, endpoint=False)
    v = np.column_stack([radius * np.cos(a), radius * np.sin(a), np.full(n, z)])
    v = np.vstack([[0.0, 0.0, z], v])
    j = np.arange(n)
    f = np.stack([np.zeros(n, dtype=int), 1 + j, 1 + (j + 1) % n], 1)
    return v, f


def _band(radius: float, z0: float, z1: float, n: int = 96) -> tuple[np.ndarray, np.ndarray]:
    a = np.linspace(0, 2 * np.pi, n, endpoint=False)
    ring = np.column_stack([radius * np.cos(a), radius * np.sin(a)])
    v = np.vstack(
        [np.column_stack([ring, np.full(n, z0)]), np.column_stack([ring, np.full(n, z1)])]
    )
    f = _strip(np.arange(n), np.arange(n, 2 * n))
    f = _orient(v, f, v[f].mean(axis=1) * np.array([1.0, 1.0, 0.0]))
    return v, f


def _merge(*meshes):
    verts, faces, off = [], [], 0
    for v, f in meshes:
        verts.append(v)
        faces.append(f + off)
        off += v.shape[0]
    return np.concatenate(verts), np.concatenate(faces)


def ring_surface(coords: np.ndarray, grid: np.ndarray, width: float, thickness: float):
    """Surface of a 2D ring extruded over ±width/2: tread, inner face and both side walls.

    Parameters
    ----------
    coords : ndarray, (nnodes, 2)
        FE node coordinates (m).
    grid : ndarray of int, (nJ, nK)
        Node lattice: J around, K through the thickness (K = -1 is the tread).
    width : float
        Axial width to draw (m).
    """
    c3 = _pad3(coords)
    outer, inner = grid[:, -1], grid[:, 0]
    hw = 0.5 * width
    ez = np.array([0.0, 0.0, 1.0])
    bld = _Builder(c3)

    def radial(sign):
        return lambda x: sign * x * np.array([1.0, 1.0, 0.0])

    # tread and inner face: their own vertex copies so that the edges stay crisp
    t0, t1 = bld.rail(outer, -hw * ez), bld.rail(outer, hw * ez)
    bld.strip(t0, t1, radial(+1))
    i0, i1 = bld.rail(inner, -hw * ez), bld.rail(inner, hw * ez)
    bld.strip(i0, i1, radial(-1))
    for s in (-1.0, 1.0):
        a, b = bld.rail(outer, s * hw * ez), bld.rail(inner, s * hw * ez)
        bld.strip(a, b, lambda x, s=s: np.tile(s * ez, (x.shape[0], 1)))
    uniq, inv, pos, faces = bld.build()
    radius = tread_radius(coords, outer)
    r_in = float(np.mean(np.hypot(*coords[inner].T)))
    r_rim = 0.62 * r_in
    rim_v, rim_f = _merge(_band(r_rim, -0.45 * width, 0.45 * width), _disk(r_rim, 0.0))
    # foundation springs: from the rim to the belt's inner layer at 36 angles
    pick = np.linspace(0, inner.size, 36, endpoint=False).astype(int)
    spoke_nodes = np.searchsorted(uniq, inner[pick])
    ang = np.arctan2(coords[inner[pick], 1], coords[inner[pick], 0])
    anchors = np.column_stack([r_rim * np.cos(ang), r_rim * np.sin(ang), np.zeros(pick.size)])
    return TyreSurface(
        kind="ring",
        nodes=uniq,
        node_of_vertex=inv,
        reference=pos,
        faces=faces.astype(np.int64),
        dim=2,
        radius=radius,
        width=width,
        node_reference=c3[uniq],
        rim_vertices=rim_v,
        rim_faces=rim_f,
        spoke_nodes=spoke_nodes,
        spoke_anchors=anchors,
    )


def torus_surface(coords: np.ndarray, grid: np.ndarray, tube_centre_radius: float):
    """Outer wall surface ``grid[:, :, -1]`` of the torus, and a rim between the clamped edges."""
    c3 = _pad3(coords)
    surf = grid[:, :, -1]  # (nJ, nI)
    nI = surf.shape[1]
    bld = _Builder(c3)
    rails = [bld.rail(surf[:, i], np.zeros(3)) for i in range(nI)]

    def away_from_tube_centre(x):
        r = np.hypot(x[:, 0], x[:, 1])
        centre = np.column_stack(
            [x[:, 0] / r * tube_centre_radius, x[:, 1] / r * tube_centre_radius, np.zeros(len(r))]
        )
        return x - centre

    for i in range(nI - 1):
        bld.strip(rails[i], rails[i + 1], away_from_tube_centre)
    uniq, inv, pos, faces = bld.build()
    tread = surf[:, nI // 2]
    radius = tread_radius(coords, tread)
    edge0, edge1 = coords[surf[:, 0]], coords[surf[:, -1]]
    r_rim = float(np.mean(np.hypot(edge0[:, 0], edge0[:, 1])))
    z0, z1 = float(edge0[:, 2].mean()), float(edge1[:, 2].mean())
    width = float(coords[:, 2].max() - coords[:, 2].min())
    rim_v, rim_f = _merge(_band(r_rim, min(z0, z1), max(z0, z1)), _disk(r_rim * 0.98, 0.0))
    return TyreSurface(
        kind="torus",
        nodes=uniq,
        node_of_vertex=inv,
        reference=pos,
        faces=faces.astype(np.int64),
        dim=3,
        radius=radius,
        width=width,
        node_reference=c3[uniq],
        rim_vertices=rim_v,
        rim_faces=rim_f,
    )


def mesh_surface(boundary) -> TyreSurface:
    """The display surface of an imported solid: its outer boundary faces and a rim.

    Parameters
    ----------
    boundary : tyremodal.solver.interop.mesh_surface.MeshSurface
        The boundary triangles (normals outward) and the clamped (rim) nodes.

    One vertex per boundary node (shared by its triangles: smooth shading); the rim is a band
    at the clamped nodes' mean radius over their axial extent, with a hub disk.
    """
    c = boundary.coords
    uniq = boundary.nodes
    faces = np.searchsorted(uniq, boundary.triangles)
    rim = c[boundary.rim_nodes]
    r_rim = float(np.mean(np.hypot(rim[:, 0], rim[:, 1]))) if rim.size else 0.0
    rim_v, rim_f = np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int64)
    if r_rim > 0:
        z0, z1 = float(rim[:, 2].min()), float(rim[:, 2].max())
        if z1 - z0 < 1e-6:  # a rim set on one circle: give the band the tyre's width
            z0, z1 = float(c[:, 2].min()), float(c[:, 2].max())
        rim_v, rim_f = _merge(_band(0.99 * r_rim, z0, z1), _disk(0.97 * r_rim, 0.5 * (z0 + z1)))
    return TyreSurface(
        kind="mesh",
        nodes=uniq,
        node_of_vertex=np.arange(uniq.size),
        reference=c[uniq].astype(float),
        faces=faces.astype(np.int64),
        dim=3,
        radius=boundary.radius,
        width=boundary.width,
        node_reference=c[uniq].astype(float),
        rim_vertices=rim_v,
        rim_faces=rim_f,
    )


def preset_mesh(preset):
    """The FE node lattice of a ring or torus preset (``StructuredMesh``), or the boundary
    surface of an imported mesh's FE model (``MeshSurface``; the model is built here), the
    ``mesh`` argument of :func:`surface_for`."""
    from tyremodal.solver.fe.model import build_model, fe_mesh
    from tyremodal.solver.interop.mesh_surface import model_surface

    if preset.kind == "mesh":
        return model_surface(build_model(preset))
    return fe_mesh(preset)


def surface_for(preset, mesh) -> TyreSurface:
    """The surface of a preset's FE mesh (``tyremodal.solver.fe.mesh.StructuredMesh``; for an
    imported mesh its :class:`~tyremodal.solver.interop.mesh_surface.MeshSurface`)."""
    if preset.kind == "mesh":
        return mesh_surface(mesh)
    if isinstance(preset, RingPreset):  # a ring, or a ring on an imported plane mesh
        width = max(float(preset.width), 3.0 * float(preset.thickness))
        return ring_surface(mesh.coords, mesh.grid, width, float(preset.thickness))
    return torus_surface(mesh.coords, mesh.grid, float(preset.tube_centre_radius))


# ---------------------------------------------------------------------------------------------
# colour bands


def band_colours(n_bands: int, cmap: str = "turbo") -> np.ndarray:
    """RGB (0-255) of each band, from the low to the high end of a matplotlib colour map."""
    import matplotlib

    m = matplotlib.colormaps[cmap]
    t = 0.08 + 0.87 * (np.arange(n_bands) + 0.5) / n_bands
    return (np.asarray(m(t))[:, :3] * 255).astype(np.uint8)


def vertex_colours(scalar: np.ndarray, vmax: float, cmap: str = "turbo") -> np.ndarray:
    """Per-vertex RGB (0-255) for a magnitude field (used by the rerun recording)."""
    import matplotlib

    m = matplotlib.colormaps[cmap]
    t = 0.08 + 0.87 * np.clip(scalar / max(vmax, 1e-300), 0.0, 1.0)
    return (np.asarray(m(t))[:, :3] * 255).astype(np.uint8)


def band_of_faces(faces: np.ndarray, scalar: np.ndarray, vmax: float, n_bands: int) -> np.ndarray:
    """Band index of each face from the mean of its vertices' magnitude."""
    s = scalar[faces].mean(axis=1) / max(vmax, 1e-300)
    return np.clip((s * n_bands).astype(int), 0, n_bands - 1)


def band_meshes(
    positions: np.ndarray, faces: np.ndarray, bands: np.ndarray, n_bands: int
) -> list[tuple[np.ndarray, np.ndarray, np.ndarray] | None]:
    """Split a mesh by face band: per band (vertex ids, compact vertices, compact faces) or None."""
    out: list = []
    order = np.argsort(bands, kind="stable")
    counts = np.bincount(bands, minlength=n_bands)
    start = 0
    for k in range(n_bands):
        sel = faces[order[start : start + counts[k]]]
        start += counts[k]
        if sel.size == 0:
            out.append(None)
            continue
        used, local = np.unique(sel, return_inverse=True)
        out.append((used, positions[used], local.reshape(sel.shape)))
    return out


PATCH_COLOUR = (230, 0, 230)
"""Magenta: the contact patch (not a colour of the turbo displacement scale)."""
WAVE_COLOUR = (20, 20, 20)
"""The arrow of the animated wave's travel."""


def _arc_arrow(radius: float, z: float, start: float, span: float, sign: float) -> np.ndarray:
    """Line segments (k, 2, 3) of an arc β ∈ [start, start + span] at ``radius`` in the plane
    z = ``z`` with an arrow head at the end the arc points to (counter-clockwise about +z for
    ``sign`` > 0)."""
    beta = np.linspace(start, start + span, 24)
    if sign < 0:
        beta = beta[::-1]
    pts = np.stack([radius * np.cos(beta), radius * np.sin(beta), np.full_like(beta, z)], axis=1)
    segs = [np.stack([pts[:-1], pts[1:]], axis=1)]
    tip, back = pts[-1], pts[-4]
    d = (tip - back) / np.linalg.norm(tip - back)
    out = np.array([tip[0], tip[1], 0.0]) / np.hypot(tip[0], tip[1])
    h = 0.08 * radius
    for side in (1.0, -1.0):
        segs.append(np.stack([tip, tip - h * d + side * 0.6 * h * out])[None])
    return np.concatenate(segs).astype(np.float32)


@dataclass(frozen=True, eq=False)
class ContactGeometry:
    """Road and contact patch of a loaded state, for display.

    Attributes
    ----------
    road_y : float
        Height of the road plane (m).
    loaded : bool
    patch_points : ndarray, (np, 3)
        Points on the contact patch (m).
    """

    road_y: float
    loaded: bool
    patch_points: np.ndarray


# ---------------------------------------------------------------------------------------------
# viser display


class ViserTyreView:
    """The tyre in a viser scene: colour-band meshes, rim, foundation springs, road, contact.

    The topology goes to the clients once per surface; a frame then updates vertex positions
    (plus the band faces when the colouring changes). Scene updates are broadcast to every client.

    Parameters
    ----------
    server : viser.ViserServer
    n_bands : int
        Colour levels of the displacement-magnitude map.
    light : bool
        No shadows (the cheap render setting).
    root : str
        Scene-tree path every node of this view hangs under (a frame: :meth:`set_offset` moves
        the whole view; a second view of the same server needs its own root).
    """

    def __init__(self, server, *, n_bands: int = 10, light: bool = False, root: str = "/view"):
        self.server = server
        self.root = root
        self.offset = 0.0
        self._root_frame = server.scene.add_frame(root, show_axes=False)
        self.n_bands = n_bands
        self.light = light
        self.colours = band_colours(n_bands)
        self.surface: TyreSurface | None = None
        self._bands: list = []
        self._band_faces: list = [None] * n_bands
        self._last_bands: np.ndarray | None = None
        self._static: list = []
        self._spokes = None
        self._arrows: list = []
        self.frames = 0

    def _mesh_kwargs(self):
        shadow = not self.light
        return dict(cast_shadow=shadow, receive_shadow=shadow, side="double", flat_shading=False)

    def set_surface(
        self,
        surface: TyreSurface,
        contact: ContactGeometry,
        static_positions,
        *,
        foundation: bool = True,
    ) -> None:
        """(Re)build the scene for a new surface or loaded state.

        The road is drawn only under a loaded tyre and the foundation springs only when the
        model has a foundation (``foundation``; so is the rim): each preset is drawn as what it
        is.
        """
        scene = self.server.scene
        for h in self._static:
            h.remove()
        self._static = []
        if self.surface is not surface:
            for h in self._bands:
                h.remove()
            self._bands = []
            self._band_faces = [None] * self.n_bands
            self._last_bands = None
            self.surface = surface
            tri = np.array([[0, 1, 2]], dtype=np.uint32)
            dummy = np.repeat(surface.reference[:1], 3, axis=0).astype(np.float32)
            for k in range(self.n_bands):
                self._bands.append(
                    scene.add_mesh_simple(
                        f"{self.root}/tyre/band_{k:02d}",
                        dummy,
                        tri,
                        color=tuple(int(c) for c in self.colours[k]),
                        **self._mesh_kwargs(),
                    )
                )
        r = surface.radius
        shadow = not self.light
        if foundation and surface.rim_vertices.size:  # a free ring has no rim
            self._static.append(
                scene.add_mesh_simple(
                    f"{self.root}/tyre/rim",
                    surface.rim_vertices.astype(np.float32),
                    surface.rim_faces.astype(np.uint32),
                    color=(165, 170, 180),
                    cast_shadow=shadow,
                    receive_shadow=shadow,
                    side="double",
                )
            )
        depth = max(2.2 * surface.width, 0.5 * r)
        if contact.loaded:
            self._static.append(
                scene.add_box(
                    f"{self.root}/road",
                    color=(72, 74, 82),
                    dimensions=(2.2 * r, 0.01, depth),
                    position=(0.0, contact.road_y - 0.005 - 1e-4, 0.0),
                    cast_shadow=False,
                    receive_shadow=shadow,
                    flat_shading=True,
                )
            )
        if contact.loaded and contact.patch_points.size:
            self._static.extend(self._patch_marks(contact, surface.width))
        self._spokes = None
        if foundation and surface.spoke_nodes.size:
            self._spokes = scene.add_line_segments(
                f"{self.root}/tyre/foundation",
                self._spoke_points(static_positions),
                colors=(120, 125, 135),
                thickness=1.5,
                thickness_units="screen",
            )
            self._static.append(self._spokes)

    def _patch_marks(self, contact: ContactGeometry, width: float) -> list:
        """The contact patch in magenta (a colour the turbo scale does not use): its points, and
        an outline on the road reaching beyond the sidewall, so it shows from the side."""
        scene = self.server.scene
        pts = contact.patch_points.astype(np.float32)
        x0, x1 = float(pts[:, 0].min()), float(pts[:, 0].max())
        y = contact.road_y + 1e-3
        zh = 0.75 * max(width, 1e-3)
        corners = np.array([[x0, y, -zh], [x1, y, -zh], [x1, y, zh], [x0, y, zh]], np.float32)
        outline = np.stack([corners, np.roll(corners, -1, axis=0)], axis=1)
        return [
            scene.add_point_cloud(
                f"{self.root}/tyre/contact_patch",
                pts,
                colors=PATCH_COLOUR,
                point_size=0.008,
                point_shape="circle",
            ),
            scene.add_line_segments(
                f"{self.root}/tyre/contact_patch_outline",
                outline,
                colors=PATCH_COLOUR,
                thickness=3.0,
                thickness_units="screen",
            ),
        ]

    def set_arrows(self, radius: float, width: float, *, spin: float, wave: int) -> None:
        """Arcs in front of the sidewall: the direction of rotation (grey, sign of ``spin``) and
        the travel of the animated wave in the axle-fixed frame (magenta; ``wave`` > 0 with the
        rotation, < 0 against it, 0 none: a standing wave)."""
        scene = self.server.scene
        for h in self._arrows:
            h.remove()
        self._arrows = []
        z = 0.5 * width + 0.02
        for name, r, sign, colour, start in (
            ("rotation", 1.12 * radius, np.sign(spin), (90, 95, 105), 0.15 * np.pi),
            ("wave", 1.22 * radius, np.sign(wave), WAVE_COLOUR, 0.58 * np.pi),
        ):
            if sign == 0:
                continue
            self._arrows.append(
                scene.add_line_segments(
                    f"{self.root}/arrows/{name}",
                    _arc_arrow(r, z, start, 0.35 * np.pi, sign),
                    colors=colour,
                    thickness=4.0,
                    thickness_units="screen",
                )
            )

    def set_offset(self, x: float) -> None:
        """Move the whole view by ``x`` (m) along the scene's x axis (side by side views)."""
        self.offset = float(x)
        self._root_frame.position = (self.offset, 0.0, 0.0)

    def clear(self) -> None:
        """Remove every node of the view (it draws nothing until the next ``set_surface``)."""
        for h in [*self._bands, *self._static, *self._arrows]:
            h.remove()
        self._bands, self._static, self._arrows = [], [], []
        self._band_faces = [None] * self.n_bands
        self._last_bands = None
        self._spokes = None
        self.surface = None

    def set_light(self, light: bool) -> None:
        """Switch shadows on the tyre's meshes (the light render setting has none)."""
        self.light = light
        for h in [*self._bands, *self._static]:
            for prop, value in (("cast_shadow", not light), ("receive_shadow", not light)):
                if hasattr(h, prop):
                    setattr(h, prop, value)

    def _spoke_points(self, node_positions) -> np.ndarray:
        s = self.surface
        return np.stack([s.spoke_anchors, node_positions[s.spoke_nodes]], axis=1).astype(np.float32)

    def show(self, positions: np.ndarray, bands: np.ndarray, node_positions=None) -> None:
        """One frame: vertex positions (V, 3), band index per face (F,), optional node positions
        (ns, 3) for the foundation springs."""
        s = self.surface
        if s is None:
            return
        same_bands = self._last_bands is not None and np.array_equal(bands, self._last_bands)
        with self.server.atomic():
            if same_bands:
                for k, h in enumerate(self._bands):
                    used = self._band_faces[k]
                    h.vertices = positions[used].astype(np.float32)
            else:
                parts = band_meshes(positions, s.faces, bands, self.n_bands)
                for k, (h, part) in enumerate(zip(self._bands, parts, strict=True)):
                    if part is None:
                        # an empty band keeps one degenerate triangle: its node stays visible
                        # and every update is a props update (vertices and faces together)
                        used = s.faces[:1, [0, 0, 0]].ravel()
                        verts, faces = positions[used], np.array([[0, 1, 2]])
                    else:
                        used, verts, faces = part
                    h.vertices = verts.astype(np.float32)
                    h.faces = faces.astype(np.uint32)
                    self._band_faces[k] = used
                self._last_bands = bands.copy()
            if self._spokes is not None and node_positions is not None:
                self._spokes.points = self._spoke_points(node_positions)
        self.frames += 1
