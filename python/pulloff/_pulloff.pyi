"""Type stubs of the native module ``pulloff._pulloff`` (PyO3). Call the functions of
:mod:`pulloff` instead: they convert, broadcast and shape the arguments these take flat."""

from typing import Any, Dict, List, Optional, Tuple

import numpy as np
import numpy.typing as npt

class ContinuationError(RuntimeError):
    """A numerical failure of the continuation (or of a model run): the message says which
    element, where on the path and why."""

def pulloff_many(
    model_json: str,
    shape: List[int],
    radius: npt.NDArray[np.float64],
    youngs_modulus: npt.NDArray[np.float64],
    poisson_ratio: npt.NDArray[np.float64],
    relative_humidity: npt.NDArray[np.float64],
    contact_angle_deg: npt.NDArray[np.float64],
    surface_tension: npt.NDArray[np.float64],
    molecular_volume: npt.NDArray[np.float64],
    temperature: npt.NDArray[np.float64],
    stiffness: Optional[npt.NDArray[np.float64]] = None,
) -> Dict[str, Any]:
    """Pull-offs at every element of the inputs broadcast to ``shape`` (each input of its own
    shape that broadcasts to it; a scalar is not copied out): flat arrays ``fixed_load``,
    ``fixed_grips`` (force, contact_radius, approach, meniscus_radius), ``lambda``, ``spring``
    (with stiffness), ``warnings`` (one per kind, numbers that differ as ranges) and
    ``warnings_at`` (flat indices). Runs without the GIL, stopping on Ctrl-C."""

def path_one(
    model_json: str,
    radius: float,
    youngs_modulus: float,
    poisson_ratio: float,
    relative_humidity: float,
    contact_angle_deg: float,
    surface_tension: float,
    molecular_volume: float,
    temperature: float,
    stiffness: List[float],
    start_force: float,
) -> Dict[str, Any]:
    """The whole path at one set of inputs (see :func:`pulloff.path`)."""

def force_curve_one(
    model_json: str,
    radius: float,
    youngs_modulus: float,
    poisson_ratio: float,
    relative_humidity: float,
    contact_angle_deg: float,
    surface_tension: float,
    molecular_volume: float,
    temperature: float,
    stiffness: List[float],
    trigger_force: Optional[float],
) -> Dict[str, Any]:
    """The force-curve cycle under each spring at one set of inputs (see :func:`pulloff.force_curve`)."""

def locus_one(
    model_json: str,
    parameter: str,
    values: npt.NDArray[np.float64],
    radius: float,
    youngs_modulus: float,
    poisson_ratio: float,
    relative_humidity: float,
    contact_angle_deg: float,
    surface_tension: float,
    molecular_volume: float,
    temperature: float,
) -> Dict[str, Any]:
    """Pull-offs against one parameter (see :func:`pulloff.locus`)."""

def run_scene(
    text: Optional[str] = None,
    file: Optional[str] = None,
    out: Optional[str] = None,
    root: Optional[str] = None,
) -> str:
    """Runs a scene (its JSON text, or its file) and returns the text of its results.json;
    writes the output set into ``out`` only when given. With ``root``, a data file that does
    not resolve (symbolic links followed) inside that folder is refused before it is read.
    Stops on Ctrl-C, inside a long fit or locus too."""

def models() -> List[Tuple[str, str]]:
    """The model families: (kind, one-line summary)."""
