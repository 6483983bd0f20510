"""vbi3d: 3D dynamics of railway trains crossing bridges.

The nouns of the package:

* :class:`~vbi3d.bridge.frame.FrameBridge` - a deck of 3D frame elements on supports;
* :class:`~vbi3d.bridge.modal.ModalBridge` - frequencies, damping and mode shapes;
* :class:`~vbi3d.bridge.track.TrackLine` - a line on the deck carrying rails (e, h);
* vehicles, trains and irregularities (``vbi3d.vehicle``, ``vbi3d.track``);
* scenarios and results (``vbi3d.scenario``, ``vbi3d.solve``).

All quantities are SI (see :mod:`vbi3d.units`).
"""

__version__ = "0.1.0"
