//! # radiosity
//!
//! A validated radiosity engine. Data flows one way:
//!
//! ```text
//! scene::load → Scene → modeling::build → Surfaces → mesh::discretize → Elements
//!   → formfactor::compute (visibility by geometry::Bvh) → FormFactors
//!   → solve::solve → Solution → render::render → Image → io::write_image
//! ```
//!
//! The library has no terminal, CLI, Python or HTTP code; it reports progress through the
//! [`progress::Progress`] trait and can be cancelled through it.

// first: the `named!` macro is used by the modules below
#[macro_use]
pub mod names;

pub mod bake;
pub mod budget;
pub mod compare;
pub mod error;
pub mod finite;
pub mod formfactor;
pub mod generate;
pub mod geometry;
pub mod grids;
pub mod io;
pub mod mesh;
pub mod modeling;
pub mod photometry;
pub mod pipeline;
pub mod progress;
pub mod render;
pub mod scene;
pub mod solve;
#[doc(hidden)]
pub mod testing;
pub mod thermal;
pub mod viewfactor;

pub use error::{Error, Result, SceneError};
