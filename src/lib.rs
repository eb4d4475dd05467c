//! whitted: a CPU Whitted/Hall ray tracer. Embree 4 (FFI) and a native Rust BVH answer the same
//! ray queries behind [`accel::Accel`]; the integrator in [`render`] shades whatever they return.
//!
//! Load a scene, build an acceleration structure, render, and read a pixel:
//!
//! ```
//! use whitted::accel::{self, Backend};
//! use whitted::render::{render, RenderOptions};
//! use whitted::scene::Scene;
//!
//! let text = r#"
//!     [camera]
//!     position = [0, 0, 5]
//!     look_at = [0, 0, 0]
//!     [render]
//!     width = 32
//!     height = 32
//!     ambient = 0
//!     [[lights]]
//!     kind = "point"
//!     position = [0, 0, 5]
//!     intensity = 1
//!     [materials.red]
//!     kd = [0.8, 0.1, 0.1]
//!     [[objects]]
//!     kind = "sphere"
//!     center = [0, 0, 0]
//!     radius = 1
//!     material = "red"
//! "#;
//! let scene = Scene::from_toml_str(text, std::path::Path::new("."))?;
//! let accel = accel::build(&scene, Backend::default_available())?;
//! let (film, stats) = render(&scene, accel.as_ref(), &RenderOptions::default())?;
//! // Lit head-on, the sphere's centre is its diffuse colour times the light.
//! let centre = film.get(16, 16);
//! assert!((centre.x - 0.8).abs() < 0.01 && centre.y < 0.11);
//! assert_eq!(stats.pixels, 32 * 32);
//! # Ok::<(), whitted::Error>(())
//! ```

pub mod accel;
pub mod error;
pub mod geometry;
pub mod job;
pub mod load;
pub mod page_buffer;
pub mod render;
pub mod scene;
pub mod settings;
pub mod tools;
pub mod util;

pub use error::{Error, Result};
