//! The macroscopic ODE model of aggregation with informed robots (docs/MODEL.md §7)
//! and its analysis: equilibria with stability, time integration,
//! pseudo-arclength continuation in ρ_I with saddle-node (fold) detection,
//! and two-parameter continuation of the folds. The `roost ode` subcommands
//! are thin wrappers around this crate; docs/ODE.md holds the mathematics.
//!
//! Data flow: [`model`] (right-hand side, Jacobian, scalar reduction) →
//! [`equilibria`] (certified root search) → [`continuation`] (branches and
//! folds) → [`bifurcation`] (panels, cross-checks) and [`foldcurve`] →
//! [`plot`] (figures). [`integrate`] is the stiff time integrator.
#![warn(missing_docs)]
#![forbid(unsafe_code)]
// The small dense linear algebra and the stage loops of the integrator index
// several arrays with one subscript; iterator chains would hide that.
#![allow(clippy::needless_range_loop)]

pub mod bifurcation;
pub mod continuation;
pub mod equilibria;
pub mod error;
pub mod fit;
pub mod foldcurve;
pub mod fsm;
pub mod integrate;
pub mod linalg;
pub mod master;
pub mod measured;
pub mod model;
pub mod num;
pub mod pchip;
pub mod plot;

pub use error::OdeError;
pub use model::{Model, ModelKind, Params, System};
