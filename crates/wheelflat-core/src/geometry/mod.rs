//! Wheel-flat geometry (physics reference, section 3).
