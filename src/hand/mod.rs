//! Robot hands: URDF loading, forward kinematics and tactile sensors.
