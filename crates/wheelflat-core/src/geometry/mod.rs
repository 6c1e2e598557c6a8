//! Wheel-flat geometry (physics reference, section 3; paper, section 3, eqs. 5-7).
//!
//! - [`shape`]: the flat shapes (fresh, rounded per eq. 7, intermediate, cosine, sampled) as the
//!   material `Delta(u)` they remove from the round wheel, and their lateral depth law `d(eta)` on
//!   the crowned rail;
//! - [`surface`]: a sampled wheel surface (removal on an arc by lateral grid, bicubic), the
//!   input a measured wheel gives;
//! - [`lateral`]: the rail's term of the gap, the crowned rail head or real profiles' lateral gap;
//! - [`flat`]: a flat on a wheel on a rail: the irregularity function `r(s)` of Tunna's improved
//!   model, the 3-D undeformed gap `h(x, y)` at flat position `s` (min h = 0), and the window of the
//!   contact plane that a potential contact area must cover;
//! - [`flat_contact`]: Kalker's normal contact of the flat at a position and force (or approach)
//!   on a potential contact area fitted to the contact area, and the contact tables (eq. 10's
//!   input) built from it.
//!
//! Conventions: `x` along the rail (rolling direction), `y` (also `eta`) lateral, origin at the
//! nominal contact point; `s` is the position of the flat centre relative to it; `r(s) >= 0` is the
//! DROP of the wheel centre. SI units.

pub mod flat;
pub mod flat_contact;
pub mod lateral;
pub mod shape;
pub mod surface;

pub use flat::{FlatGap, LateralLaw, Pca, WheelFlat, Window};
pub use flat_contact::{
    contact_table, contact_table_cancellable, FlatContact, FlatContactOptions, FlatContactSolver,
};
pub use lateral::{LateralGap, RailTerm};
pub use shape::{
    circle, default_rounded_length, fresh_depth, fresh_length, FlatShape, MAX_DEPTH_FRACTION,
};
pub use surface::{SurfaceGrid, MAX_SURFACE_SAMPLES};
