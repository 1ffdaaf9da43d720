"""The 3D view: the robot and the patient's arm (``arm``), their geometry (``geometry``) and a
robot drawn from its URDF (``urdf``)."""

__all__: list[str] = []
