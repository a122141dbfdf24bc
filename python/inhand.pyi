"""inhand: online in-hand object localization (a particle filter over hand kinematics and
touch), the Rust library's Python binding.

Every entry point runs the command line's own code: ``Tracker`` is ``inhand track``'s filter
(its flags, its configuration, its JSON-lines decoder and its estimate lines), ``simulate`` and
``evaluate`` are the subcommands with ``--json``. Bad input raises ``ValueError`` with the
message the CLI prints. The GIL is released while Rust works.
"""

from os import PathLike
from typing import Any, Dict, List, Mapping, Optional, Sequence, Union

import numpy as np
import numpy.typing as npt

__version__: str

_Path = Union[str, "PathLike[str]"]
_Pose = Mapping[str, Sequence[float]]

class Tracker:
    """The particle filter of ``inhand track`` for one hand and one object.

    A tracker is shared safely between threads: calls are serialised by a lock, and ``step``
    releases the GIL while the filter runs.
    """

    @staticmethod
    def from_files(
        hand: _Path,
        object: _Path,
        config: Optional[Union[str, Mapping[str, Any]]] = None,
        sensors: str = "hand",
        init: Optional[Sequence[float]] = None,
        backend: str = "cpu",
    ) -> "Tracker":
        """A tracker as ``inhand track --hand --object --config --sensors --init --backend``
        builds it.

        Args:
            hand: the URDF of the hand.
            object: the object's mesh, OBJ or STL, in metres.
            config: the tracker configuration as JSON text or a dict: any subset of the fields
                ``track --config`` reads (``particles``, ``seed``, ``init``, ...). A path is
                refused (``ValueError``): pass the file's text.
            sensors: ``"hand"`` (the hand's own sensors) or ``"skin"`` (one on every
                phalanx), as ``track --sensors``.
            init: the initial guess ``[x, y, z, qx, qy, qz, qw]`` of the object in the world
                (metres, unit quaternion), spread 10 mm / 10° as ``track --init``; required
                unless ``config`` has an ``"init"``, and then it replaces it.
            backend: ``"cpu"`` or ``"gpu"`` (the first wgpu adapter).

        Raises:
            ValueError: a bad argument, file or configuration, with the CLI's message.
        """

    @property
    def joint_names(self) -> List[str]:
        """The actuated joints in the URDF's order: the order of a joint array given to
        ``step`` (mimic joints are computed from the URDF and never given)."""

    @property
    def sensor_names(self) -> List[str]:
        """The tactile sensors: the keys of ``step``'s ``tactile``."""

    def step(
        self,
        t: float,
        joints: Union[Mapping[str, float], Sequence[float], npt.ArrayLike],
        palm: Optional[_Pose] = None,
        tactile: Optional[Mapping[str, Union[bool, float]]] = None,
        vision: None = None,
    ) -> Dict[str, Any]:
        """One filter step, as ``inhand track`` steps on one line of JSON-lines input.

        Args:
            t: seconds, never smaller than the previous step's.
            joints: radians (metres for prismatic joints) of every actuated joint: a dict by
                name, or an array / sequence in ``joint_names`` order.
            palm: the palm (the URDF's root link) in the world, ``{"p": [x, y, z],
                "q": [x, y, z, w]}``; ``None`` keeps the previous step's (the world frame at
                first).
            tactile: sensor name -> ``True``/``False``, or a force in newtons (contact above
                0.5 N); sensors not given are not in contact.
            vision: reserved for vision measurements; must be ``None`` for now.

        Returns:
            The estimate line ``inhand track`` writes, as a dict: ``line`` (the number of
            this call), ``t``, ``stamp_ns``, ``pose`` ``{"p", "q"}``, ``covariance`` (6x6 over
            ``[v (m), w (rad)]``), ``ess``, ``plausible``, ``plausible_now``, ``acquired``,
            ``contradicting_links``, ``log_likelihood``, ``best_log_likelihood``,
            ``switched``, ``recovered``, ``contacts``, ``mean``.

        Raises:
            ValueError: a bad measurement (named ``step:<call>: field '...'``, as ``track``
                names a line); the tracker's state is then unchanged.
        """

    def particles(self) -> "npt.NDArray[np.float64]":
        """The cloud as the last step weighed it, before its resampling: an (N, 7) array of
        ``[x, y, z, qx, qy, qz, qw]``, the object in the world (before the first step: the
        initial cloud). A copy; rows aligned with ``log_weights()``."""

    def log_weights(self) -> "npt.NDArray[np.float64]":
        """The (N,) log-weights of ``particles()``, row by row: accumulated since the last
        resampling, not normalised (the step's ``mean``, ``covariance`` and ``ess`` are those
        of these weights); zeros before the first step. A copy."""

def simulate(**flags: Any) -> Dict[str, Any]:
    """``inhand simulate --json`` in-process: returns its JSON object as a dict.

    Flags as on the command line: ``particles=50`` for ``--particles 50``, underscores for
    hyphens, ``True`` for a switch (``None``/``False`` leave it out), lists for
    comma-separated values, paths as str or os.PathLike.

    Raises:
        ValueError: a bad flag (clap's message) or a refused run (the CLI's message).
    """

def evaluate(**flags: Any) -> Dict[str, Any]:
    """``inhand evaluate --json`` in-process: returns its JSON object as a dict; flags as for
    ``simulate``.

    Raises:
        ValueError: a bad flag or a refused run, with the CLI's message.
    """
