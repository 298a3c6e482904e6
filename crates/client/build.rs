//! Generates the client from the checked-in spec: openapi/openapi.json (OpenAPI
//! 3.1, from utoipa) → 3.0 (src/openapi31.rs) → progenitor → $OUT_DIR/codegen.rs.

#[path = "src/openapi31.rs"]
#[allow(dead_code)]
mod openapi31;

use std::path::PathBuf;

fn main() {
    let manifest = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").unwrap());
    let spec_path = manifest.join("../../openapi/openapi.json");
    println!("cargo:rerun-if-changed={}", spec_path.display());
    println!("cargo:rerun-if-changed=src/openapi31.rs");
    let text = std::fs::read_to_string(&spec_path)
        .unwrap_or_else(|e| panic!("cannot read {}: {e}", spec_path.display()));
    let v31: serde_json::Value = serde_json::from_str(&text).expect("openapi.json is not JSON");
    let v30 = openapi31::convert(v31);
    let spec: openapiv3::OpenAPI =
        serde_json::from_value(v30).expect("converted spec is not valid OpenAPI 3.0");
    let mut generator = progenitor::Generator::default();
    let tokens = generator
        .generate_tokens(&spec)
        .expect("progenitor could not generate the client");
    let ast = syn::parse2(tokens).expect("generated code does not parse");
    let out = PathBuf::from(std::env::var("OUT_DIR").unwrap()).join("codegen.rs");
    std::fs::write(out, prettyplease::unparse(&ast)).unwrap();
}
