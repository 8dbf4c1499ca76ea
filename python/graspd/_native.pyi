"""Type hints of graspd._native, the PyO3 bindings to graspd-core (see src/lib.rs).

Requests and results cross as JSON of graspd-core's own types; graspd.core wraps them.
"""

from typing import Callable, List, Optional

CORE_VERSION: str
"""The version of graspd-core built in."""

class Mesh:
    """A repaired triangle mesh in metres (graspd-core's Mesh)."""

    @staticmethod
    def load(path: str, units: str = "m", format: Optional[str] = None, name: Optional[str] = None) -> "Mesh":
        """Loads and repairs a mesh file; coordinates in ``units`` (m, mm, cm, in) become metres."""
    @staticmethod
    def load_bytes(data: bytes, units: str = "m", format: Optional[str] = None, name: Optional[str] = None) -> "Mesh":
        """Loads and repairs a mesh from a file's bytes."""
    @staticmethod
    def from_buffers(vertices: bytes, faces: bytes, units: str = "m") -> "Mesh":
        """Repairs a triangle list: little-endian f64 x, y, z per vertex, i64 indices, three per face."""
    def report_json(self) -> str:
        """The MeshReport as JSON (SI units)."""
    def vertices_bytes(self) -> bytes:
        """The repaired vertices (m), little-endian f64, x, y, z per vertex."""
    def faces_bytes(self) -> bytes:
        """The repaired triangles, little-endian u32, three per triangle."""
    @property
    def name(self) -> Optional[str]:
        """The mesh's name, if any."""

def score(mesh: Mesh, request_json: str) -> str:
    """{"grasps": [GraspSpec], "settings": ScoreSettings} -> {"results": [GraspScore or {"index", "error"}]}."""

def plan(mesh: Mesh, request_json: str, on_event: Optional[Callable[[str], object]] = None) -> str:
    """PlanRequest JSON -> PlanResult JSON; on_event gets each event's JSON."""

def resolve_gripper(choice_json: str) -> str:
    """A gripper choice (preset name, preset with overrides, custom) -> the full Gripper JSON."""

def presets() -> List[str]:
    """The gripper presets' names."""
