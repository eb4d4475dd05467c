//! whitted's integration tests, one binary (one link of the crate) with a module per area.
//! Run with `cargo test --release`; a module alone with `cargo test --release --test it cli::`.

mod common;

mod bad_input;
mod cli;
mod environment;
mod farm;
mod filtering;
mod gltf;
mod instancing;
mod obj_fast;
mod parity;
mod ply;
mod properties;
mod regions;
mod secondary_packets;
mod shading;
mod shadow_packets;
mod textures;
mod transforms;
