"""The chapter's methods: the camera model, the target, the SVD tools (§2.2), the direct
parameter method (§2), vanishing points and the orthocenter (§2.5), the projection matrix method
(§3), and the result of a calibration.  Imports nothing from the other folders."""
