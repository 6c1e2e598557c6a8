//! Elastic wheel-rail normal contact (physics reference, sections 1 and 2).
