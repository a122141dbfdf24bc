//! The independent CPU reference backend on parry3d.
