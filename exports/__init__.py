"""Writers for the fabricated robot: STL, URDF, USD, MJCF."""
