//! Integration tests, one binary: whole frames, the command line, loaders and models.

mod cli;
mod common;
mod culling;
mod frames;
mod framing;
mod fuzz;
mod glyphs;
mod lighting;
mod loader_digests;
mod loaders;
mod models;
mod previews;
mod properties;
mod roundtrip;
mod screen;
mod textures;
mod threads;
mod viewer;
