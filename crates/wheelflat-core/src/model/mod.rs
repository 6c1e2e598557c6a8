//! The coupled vehicle-track model (physics reference, section 4).
