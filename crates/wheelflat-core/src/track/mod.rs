//! Rails, sleepers, railpads and ballast (physics reference, section 4).
