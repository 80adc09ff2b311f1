"""PyBullet scene of a house layout, and its first-person camera.

The whole static house (walls, floors, ceilings, furniture, decorations) is merged into one
mesh with one texture (the atlas), so TinyRenderer draws it in a single call; only the few
pybullet_data meshes are separate bodies.
"""

from __future__ import annotations

import contextlib
import ctypes
import os
import sys
import tempfile

import numpy as np

from sb3_aux.envs import textures
from sb3_aux.envs.house_layout import DOOR_HEIGHT, WALL_HEIGHT, HouseLayout, Material, Part

CAMERA_HEIGHT = 1.0
FIELD_OF_VIEW = 90.0
NEAR, FAR = 0.05, 20.0
RENDERERS = ("tiny", "egl")
_CYLINDER_SIDES = 10


class MeshBuilder:
    """Accumulates textured, flat-shaded triangles: vertices, normals, uvs (N, .) and indices."""

    def __init__(self) -> None:
        self.vertices: list[np.ndarray] = []
        self.normals: list[np.ndarray] = []
        self.uvs: list[np.ndarray] = []
        self.count = 0
        self.indices: list[np.ndarray] = []

    def quad(self, corners: np.ndarray, normal: np.ndarray, uv: np.ndarray) -> None:
        """One quad from (4, 3) corners in counter-clockwise order seen from ``normal``'s side."""
        self.vertices.append(corners)
        self.normals.append(np.repeat(normal[None], 4, axis=0))
        self.uvs.append(uv)
        self.indices.append(self.count + np.array([0, 1, 2, 0, 2, 3]))
        self.count += 4

    def textured_quad(self, origin, u_axis, v_axis, normal, material: Material, tile: float | None) -> None:
        """A rectangle ``origin + s u_axis + t v_axis``; textured slots repeat every ``tile`` metres.

        The atlas cannot wrap, so a repeating texture is drawn as several quads of one tile each.
        """
        origin, u_axis, v_axis, normal = (np.asarray(a, dtype=np.float64) for a in (origin, u_axis, v_axis, normal))
        if material.colour is not None:
            u, v = textures.palette_uv(material.colour)
            self.quad(_corners(origin, u_axis, v_axis), normal, np.array([[u, v]] * 4))
            return
        u0, v0, u1, v1 = textures.slot_uv_rect(material.slot)
        length_u, length_v = np.linalg.norm(u_axis), np.linalg.norm(v_axis)
        steps_u = [0.0, 1.0] if tile is None else _tile_edges(length_u, tile)
        steps_v = [0.0, 1.0] if tile is None else _tile_edges(length_v, tile)
        for a, b in zip(steps_u[:-1], steps_u[1:]):
            for c, d in zip(steps_v[:-1], steps_v[1:]):
                corner = origin + a * u_axis + c * v_axis
                span_u, span_v = (b - a) * u_axis, (d - c) * v_axis
                # A partial tile shows the matching part of the texture, not a squeezed copy.
                fu = 1.0 if tile is None else (b - a) * length_u / tile
                fv = 1.0 if tile is None else (d - c) * length_v / tile
                ue, ve = u0 + fu * (u1 - u0), v0 + fv * (v1 - v0)
                uv = np.array([[u0, v0], [ue, v0], [ue, ve], [u0, ve]])
                self.quad(_corners(corner, span_u, span_v), normal, uv)

    def part(self, part: Part) -> None:
        centre = np.asarray(part.centre)
        hx, hy, hz = part.half_extents
        if part.shape == "box":
            self.box(centre - (hx, hy, hz), centre + (hx, hy, hz), part.material)
        elif part.shape == "cylinder":
            self._revolved(centre, hx, hz, part.material, sphere=False)
        else:
            self._revolved(centre, hx, hx, part.material, sphere=True)

    def box(self, low, high, material: Material) -> None:
        """An axis-aligned box without its bottom face."""
        for origin, u_axis, v_axis, normal in box_sides(low, high):
            self.textured_quad(origin, u_axis, v_axis, normal, material, None)
        (x0, y0, _), (x1, y1, z1) = low, high
        self.textured_quad((x0, y0, z1), (x1 - x0, 0, 0), (0, y1 - y0, 0), (0, 0, 1), material, None)

    def _revolved(self, centre: np.ndarray, radius: float, half_height: float, material: Material, sphere: bool) -> None:
        """A low-poly cylinder (with top cap) or sphere (stacked bands) around the z axis."""
        angles = np.linspace(0, 2 * np.pi, _CYLINDER_SIDES + 1)
        if sphere:
            latitudes = np.linspace(-np.pi / 2, np.pi / 2, 6)
            rings = [(radius * np.cos(a), centre[2] + radius * np.sin(a)) for a in latitudes]
        else:
            rings = [(radius, centre[2] - half_height), (radius, centre[2] + half_height)]
        u, v = (textures.palette_uv(material.colour) if material.colour is not None else
                np.mean(np.reshape(textures.slot_uv_rect(material.slot), (2, 2)), axis=0))
        uv = np.array([[u, v]] * 4)
        for (r0, z0), (r1, z1) in zip(rings[:-1], rings[1:]):
            for a, b in zip(angles[:-1], angles[1:]):
                corners = np.array([
                    (centre[0] + r0 * np.cos(a), centre[1] + r0 * np.sin(a), z0),
                    (centre[0] + r0 * np.cos(b), centre[1] + r0 * np.sin(b), z0),
                    (centre[0] + r1 * np.cos(b), centre[1] + r1 * np.sin(b), z1),
                    (centre[0] + r1 * np.cos(a), centre[1] + r1 * np.sin(a), z1),
                ])
                normal = corners.mean(axis=0) - centre
                if not sphere:
                    normal[2] = 0.0
                # Unit length: TinyRenderer appears to renormalise a file mesh's normals in place at
                # every render, and a non-unit one flipped a pixel between renders (LOG section 19).
                self.quad(corners, normal / np.linalg.norm(normal), uv)
        if not sphere:
            top = centre[2] + half_height
            for a, b in zip(angles[:-1], angles[1:]):
                corners = np.array([
                    (centre[0], centre[1], top), (centre[0], centre[1], top),
                    (centre[0] + radius * np.cos(a), centre[1] + radius * np.sin(a), top),
                    (centre[0] + radius * np.cos(b), centre[1] + radius * np.sin(b), top),
                ])
                self.quad(corners[[0, 2, 3, 1]], np.array([0.0, 0.0, 1.0]), uv)

    def arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        return (np.concatenate(self.vertices), np.concatenate(self.normals), np.concatenate(self.uvs),
                np.concatenate(self.indices))


def _corners(origin: np.ndarray, u_axis: np.ndarray, v_axis: np.ndarray) -> np.ndarray:
    return np.array([origin, origin + u_axis, origin + u_axis + v_axis, origin + v_axis])


def _tile_edges(length: float, tile: float) -> list[float]:
    """Fractions of a side of ``length`` metres at which tiles of ``tile`` metres start."""
    edges = list(np.arange(0.0, length, tile) / length) + [1.0]
    return edges if edges[-2] < 1.0 - 1e-9 else edges[:-1]


def box_sides(low, high) -> list[tuple[tuple, tuple, tuple, tuple]]:
    """(origin, u axis, v axis, outward normal) of the 4 vertical faces of an axis-aligned box."""
    (x0, y0, z0), (x1, y1, z1) = low, high
    up = (0, 0, z1 - z0)
    return [
        ((x1, y0, z0), (0, y1 - y0, 0), up, (1, 0, 0)),
        ((x0, y1, z0), (0, y0 - y1, 0), up, (-1, 0, 0)),
        ((x1, y1, z0), (x0 - x1, 0, 0), up, (0, 1, 0)),
        ((x0, y0, z0), (x1 - x0, 0, 0), up, (0, -1, 0)),
    ]


def _wall_face(mesh: MeshBuilder, start, normal, length: float, z0: float, z1: float, material: Material, tile) -> None:
    """A vertical rectangle from ``start`` (x, y) running ``length`` m with ``normal`` on its left."""
    along = np.array([-normal[1], normal[0], 0.0])
    mesh.textured_quad((start[0], start[1], z0), along * length, (0, 0, z1 - z0), (*normal, 0), material, tile)


def _room_walls(mesh: MeshBuilder, room, doors: list[tuple[float, float, float, float]]) -> None:
    """The four inner wall surfaces of a room in its wallpaper, with its doorways left open."""
    x0, y0, x1, y1 = room.bounds
    material = Material(slot=room.wall_slot)
    sides = (((x0, y0), (1, 0), y1 - y0), ((x1, y0), (0, 1), x1 - x0), ((x1, y1), (-1, 0), y1 - y0), ((x0, y1), (0, -1), x1 - x0))
    for start, normal, length in sides:
        along = np.array([-normal[1], normal[0]])
        openings = []
        for door in doors:
            corners = np.array([[door[0], door[1]], [door[2], door[3]]])
            offsets = (corners - start) @ np.asarray(normal, float)
            spans = np.sort((corners - start) @ along)
            if np.any(np.abs(offsets) < 1e-6) and spans[1] > 0 and spans[0] < length:
                openings.append((max(spans[0], 0.0), min(spans[1], length)))
        edge = 0.0
        for lo, hi in sorted(openings) + [(length, length)]:
            if lo > edge:
                _wall_face(mesh, np.asarray(start) + along * edge, normal, lo - edge, 0.0, WALL_HEIGHT, material, 1.0)
            if hi > lo:
                _wall_face(mesh, np.asarray(start) + along * lo, normal, hi - lo, DOOR_HEIGHT, WALL_HEIGHT, material, 1.0)
            edge = max(edge, hi)


def house_mesh(layout: HouseLayout) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Vertices (N, 3), normals (N, 3), uvs (N, 2) and triangle indices (T*3,) of the static house."""
    mesh = MeshBuilder()
    ceiling = Material(slot=layout.ceiling_slot)
    for k, room in enumerate(layout.rooms):
        x0, y0, x1, y1 = room.bounds
        floor = Material(slot=room.floor_slot)
        mesh.textured_quad((x0, y0, 0), (x1 - x0, 0, 0), (0, y1 - y0, 0), (0, 0, 1), floor, tile=1.0)
        mesh.textured_quad((x0, y1, WALL_HEIGHT), (x1 - x0, 0, 0), (0, y0 - y1, 0), (0, 0, -1), ceiling, tile=2.0)
    for room in layout.rooms:
        _room_walls(mesh, room, layout.doors)
    for x0, y0, x1, y1 in layout.doors:
        # The jambs: the two faces of the opening that look across the passage.
        if x1 - x0 < y1 - y0:
            jambs = (((x1, y0), (0, 1), x1 - x0), ((x0, y1), (0, -1), x1 - x0))
        else:
            jambs = (((x0, y0), (1, 0), y1 - y0), ((x1, y1), (-1, 0), y1 - y0))
        for start, normal, length in jambs:
            _wall_face(mesh, start, normal, length, 0.0, DOOR_HEIGHT, layout.door_frame, None)
    for x0, y0, x1, y1 in layout.doors:
        mesh.textured_quad((x0, y1, DOOR_HEIGHT), (x1 - x0, 0, 0), (0, y0 - y1, 0), (0, 0, -1), layout.door_frame, None)
        mesh.textured_quad((x0, y0, 0.001), (x1 - x0, 0, 0), (0, y1 - y0, 0), (0, 0, 1), layout.door_frame, None)
    for item in layout.items:
        for part in item.parts:
            mesh.part(part)
    return mesh.arrays()


def write_obj(path: str, vertices: np.ndarray, normals: np.ndarray, uvs: np.ndarray, indices: np.ndarray) -> None:
    """Wavefront OBJ of a mesh whose vertex k has position, normal and uv k. The numbers are
    written exactly (``%.17g`` round-trips a float64), so the loaded mesh renders as the arrays
    do, given unit normals (docs/LOG.md section 19)."""
    corners = indices.reshape(-1, 3) + 1  # OBJ counts from 1
    with open(path, "w") as obj:
        np.savetxt(obj, vertices, fmt="v %.17g %.17g %.17g")
        np.savetxt(obj, uvs, fmt="vt %.17g %.17g")
        np.savetxt(obj, normals, fmt="vn %.17g %.17g %.17g")
        np.savetxt(obj, np.repeat(corners, 3, axis=1), fmt="f %d/%d/%d %d/%d/%d %d/%d/%d")


class HouseScene:
    """One PyBullet client showing one house at a time, with a first-person camera.

    :param resolution: image side in pixels.
    :param renderer: "tiny" (PyBullet's TinyRenderer, on the CPU) or "egl" (OpenGL through
        PyBullet's EGL plugin: fast on a GPU machine, slow on a CPU-only one).
    """

    def __init__(self, resolution: int, renderer: str = "tiny"):
        if renderer not in RENDERERS:
            raise ValueError(f"renderer must be one of {RENDERERS}, got {renderer!r}.")
        with _quiet_stdout():
            import pybullet
            import pybullet_data
            from pybullet_utils import bullet_client

            self.client = bullet_client.BulletClient(connection_mode=pybullet.DIRECT)
        self._p = pybullet
        self.resolution = resolution
        self.renderer = renderer
        self.renderer_flag = pybullet.ER_TINY_RENDERER
        if renderer == "egl":
            self._load_egl()
        self.client.setAdditionalSearchPath(pybullet_data.getDataPath())
        # The file cache would keep every house's mesh for the client's lifetime (see _house_body);
        # resetSimulation leaves this setting as it is.
        self.client.setPhysicsEngineParameter(enableFileCaching=0)
        self._atlas_path = textures.atlas_path()
        self.projection = self.client.computeProjectionMatrixFOV(FIELD_OF_VIEW, 1.0, NEAR, FAR)
        self.layout: HouseLayout | None = None

    def _load_egl(self) -> None:
        import importlib.util

        plugin = importlib.util.find_spec("eglRenderer")
        with _quiet_stdout():  # the plugin reports the GL driver it found
            loaded = -1 if plugin is None else self.client.loadPlugin(plugin.origin, "_eglRendererPlugin")
        if loaded < 0:
            raise RuntimeError("renderer='egl' could not load PyBullet's EGL plugin (no EGL driver?); use renderer='tiny'.")
        self.renderer_flag = self._p.ER_BULLET_HARDWARE_OPENGL

    def _house_body(self, layout: HouseLayout) -> int:
        """The house's static body, its mesh loaded from a temporary OBJ file. EGL's plugin only
        draws meshes loaded from files. PyBullet never frees a mesh given as arrays, not on
        ``resetSimulation`` nor on disconnect (about 3 MB per house), while one loaded from a
        file with file caching off is freed by the next reset. Without the cache the renderers
        read the file when the body is made, so it must outlive ``createMultiBody``."""
        with tempfile.TemporaryDirectory() as folder:
            path = os.path.join(folder, f"house_{layout.seed}.obj")
            write_obj(path, *house_mesh(layout))
            return self.client.createMultiBody(
                baseVisualShapeIndex=self.client.createVisualShape(self._p.GEOM_MESH, fileName=path)
            )

    def show(self, layout: HouseLayout) -> None:
        """Replace the scene by ``layout``'s house."""
        client = self.client
        # A reset frees the previous house's meshes; it also drops textures, so reload the atlas.
        with _quiet_stdout():  # the reset prints PyBullet's banner again
            client.resetSimulation()
        texture = client.loadTexture(self._atlas_path)
        body = self._house_body(layout)
        client.changeVisualShape(body, -1, textureUniqueId=texture, rgbaColor=[1, 1, 1, 1])
        for item in layout.items:
            if item.mesh is not None:
                x, y, z, yaw, scale = item.mesh_pose
                mesh = client.createVisualShape(self._p.GEOM_MESH, fileName=item.mesh, meshScale=[scale] * 3)
                orientation = client.getQuaternionFromEuler([np.pi / 2, 0, yaw])
                client.createMultiBody(baseVisualShapeIndex=mesh, basePosition=[x, y, z], baseOrientation=orientation)
        self.layout = layout

    def render(self, x: float, y: float, yaw: float) -> tuple[np.ndarray, np.ndarray]:
        """Camera at (x, y, 1 m) looking along ``yaw``: RGB (H, W, 3) uint8 and depth (H, W) float32 m."""
        eye = [x, y, CAMERA_HEIGHT]
        target = [x + np.cos(yaw), y + np.sin(yaw), CAMERA_HEIGHT]
        view = self.client.computeViewMatrix(eye, target, [0, 0, 1])
        side = self.resolution
        _, _, rgba, z_buffer, _ = self.client.getCameraImage(
            side, side, view, self.projection, renderer=self.renderer_flag, shadow=0,
            lightDirection=self.layout.light_direction, flags=self._p.ER_NO_SEGMENTATION_MASK,
        )
        rgb = np.asarray(rgba, dtype=np.uint8).reshape(side, side, 4)[:, :, :3]
        z_buffer = np.asarray(z_buffer, dtype=np.float32).reshape(side, side)
        depth = FAR * NEAR / (FAR - (FAR - NEAR) * z_buffer)
        return rgb, depth

    def __del__(self) -> None:
        self.close()

    def close(self) -> None:
        client, self.client = getattr(self, "client", None), None
        if client is not None:
            with contextlib.suppress(Exception), _quiet_stdout():
                client.disconnect()


@contextlib.contextmanager
def _quiet_stdout():
    """PyBullet prints a build banner on import and connect; keep it out of users' output."""
    sys.stdout.flush()
    try:
        stdout = os.dup(1)
    except OSError:
        yield
        return
    with open(os.devnull, "w") as devnull:
        os.dup2(devnull.fileno(), 1)
        try:
            yield
        finally:
            ctypes.CDLL(None).fflush(None)  # the banner sits in C's stdio buffer until flushed
            os.dup2(stdout, 1)
            os.close(stdout)
