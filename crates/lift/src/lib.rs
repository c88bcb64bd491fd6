//! From 2D annotations to 3D poses.
