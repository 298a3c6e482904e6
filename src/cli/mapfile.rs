//! Loading a map file for the CLI: the JSON map model (placeholder).
