"""One camera frame through the whole inspection: register on the steel, segment, merge into the map.

``inspect_and_map`` is what the inspector node runs per synchronised (image, depth) pair, and what
the benchmark and the tests run on simulated frames without DDS.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .defect_map import DefectMap, FrameUpdate
from .fiducials import MarkerMasker
from .inspector import CorrosionInspector, InspectionResult
from .steel_registration import CameraModel, RegistrationParams, SteelFrame, register_frame


@dataclass
class MappedFrame:
    """What one frame gave: the inspection (rust on the steel only), the registration, the map update."""

    result: InspectionResult
    steel: SteelFrame
    update: FrameUpdate


def inspect_and_map(
    inspector: CorrosionInspector,
    defect_map: DefectMap,
    rgb: np.ndarray,
    xyz: np.ndarray,
    camera: CameraModel,
    T_map_cam: np.ndarray,
    stamp: float,
    registration: RegistrationParams,
    map_threshold: float = 0.7,
    markers: MarkerMasker | None = None,
) -> MappedFrame:
    """Register ``xyz`` (the depth of ``rgb``), inspect only the steel pixels, merge the regions.

    The map takes the rust pixels whose probability exceeds ``map_threshold`` (of those the
    inspector called rust): the shipped model was trained on masks drawn generously around the
    patches and over-segments their rims at its own threshold (measured in the README).

    Raises:
        RegistrationError: the frame cannot be put on the steel (the map counts it as refused).
        ImageFormatError, MaskCopyError: an image the net cannot take.
        DefectMapError: inconsistent shapes or a bad pose.
    """
    from .steel_registration import RegistrationError

    if camera.width != rgb.shape[1] or camera.height != rgb.shape[0]:
        defect_map.refuse()
        raise RegistrationError(
            f"camera_info is {camera.width}x{camera.height}, the image {rgb.shape[1]}x{rgb.shape[0]}"
        )
    try:
        steel = register_frame(xyz, registration, image_shape=rgb.shape[:2])
    except RegistrationError:
        defect_map.refuse()
        raise
    inspected = steel.steel
    if markers is not None:
        # Markers are stickers, not rust: not inspected, but still seen (a view that found the
        # marker votes "no rust" there against a view that missed it).
        mmask, _ = markers.mask(rgb)
        if mmask.any():
            inspected = inspected & ~mmask
    result = inspector.inspect(rgb, steel=inspected)
    prob = result.probability()
    rust = result.mask & (prob > map_threshold)
    update = defect_map.add_frame(steel, xyz, rust, prob, camera, T_map_cam, stamp)
    return MappedFrame(result=result, steel=steel, update=update)
