//! The lumped vehicle of eq. 4 (physics reference, section 4).
