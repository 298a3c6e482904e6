//! A typed HTTP client for the skyplan service.
//!
//! The code is generated at build time by progenitor from the checked-in
//! OpenAPI document `openapi/openapi.json` (converted from 3.1 to 3.0 by
//! [`openapi31`]); nothing here is written by hand but that conversion.

pub mod openapi31;

#[allow(clippy::all, unused, missing_docs, rustdoc::all)]
mod generated {
    include!(concat!(env!("OUT_DIR"), "/codegen.rs"));
}

pub use generated::*;

/// The HTTP client crate the generated code is built on (for custom headers,
/// e.g. `Authorization: Bearer KEY`, via [`Client::new_with_client`]).
pub use reqwest;
