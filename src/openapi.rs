//! The OpenAPI 3.1 document, generated from the handlers and types (utoipa).
//!
//! `info` is set explicitly here (not from `CARGO_PKG_*`, which utoipa reads
//! in a macro cargo does not track); a unit test keeps `info.version` equal to
//! the package version. The core's wire types carry no validation attributes
//! (the core stays free of HTTP concerns), so [`spec`] adds the range
//! constraints that validation enforces to their schemas.

use serde_json::{json, Value};
use std::sync::OnceLock;
use utoipa::openapi::security::{Http, HttpAuthScheme, SecurityScheme};
use utoipa::{Modify, OpenApi};

/// The API version (kept equal to the package version by a test).
pub const API_VERSION: &str = "0.1.0";

#[derive(OpenApi)]
#[openapi(
    info(
        title = "skyplan",
        version = "0.1.0",
        description = "UAV path planning as a service: upload maps with polygon, circle and curved obstacles \
            (preprocessed server-side: arc obstacles gridded, concave polygons filled convex), then plan global \
            paths with standard A* or the improved A* of Bai et al., \"UAV Path Planning Based on Improved A* and \
            DWA Algorithms\" (2021). Errors are RFC 9457 problem details (application/problem+json). When the \
            server has API keys configured, every route except /healthz, /readyz, /metrics, /openapi.json and \
            /docs requires `Authorization: Bearer KEY`, and maps are private to the key that uploaded them.",
        license(name = "MIT OR Apache-2.0", identifier = "MIT OR Apache-2.0"),
    ),
    paths(
        crate::maps::create_map,
        crate::maps::list_maps,
        crate::maps::get_map,
        crate::maps::get_grid,
        crate::maps::delete_map,
        crate::pictures::render,
        crate::plan::plan_global,
        crate::simulate::simulate,
        crate::local::upgrade,
        crate::ops::healthz,
        crate::ops::readyz,
        crate::ops::metrics,
        crate::ops::openapi_json,
    ),
    components(schemas(
        crate::error::Problem,
        crate::maps::MapDetail,
        crate::maps::MapSummary,
        crate::maps::MapPage,
        crate::maps::MapGrid,
        crate::plan::GlobalPlanBody,
        crate::simulate::SimulateBody,
        skyplan_core::sim::SimResult,
        skyplan_core::sim::Outcome,
        skyplan_core::dwa::PlannerKind,
        skyplan_core::params::VehicleParams,
        skyplan_core::params::DwaParams,
        skyplan_core::detection::Pose,
        skyplan_core::detection::Velocity,
        skyplan_core::detection::Detection,
        skyplan_core::detection::DetectionKind,
        skyplan_core::detection::Frame,
        crate::local::protocol::ClientFrame,
        crate::local::protocol::StartFrame,
        crate::local::protocol::TickFrame,
        crate::local::protocol::ServerFrame,
        crate::local::protocol::ReadyFrame,
        crate::local::protocol::CommandFrame,
        crate::local::protocol::CommandStatus,
        crate::local::protocol::ErrorFrame,
        crate::ops::Health,
        skyplan_core::map::MapSpec,
        skyplan_core::map::Bounds,
        skyplan_core::map::Obstacle,
        skyplan_core::map::CurveSegment,
        skyplan_core::map::Coord,
        skyplan_core::preprocess::ProcessedMapView,
        skyplan_core::preprocess::ProcessedPolygon,
        skyplan_core::grid::RleGrid,
        skyplan_core::plan::Plan,
        skyplan_core::plan::Algorithm,
    )),
    modifiers(&BearerAuth),
    tags(
        (name = "maps", description = "Upload, list, inspect and delete maps"),
        (name = "planning", description = "Global path planning"),
        (name = "operations", description = "Health, readiness, metrics, this document"),
    )
)]
pub struct ApiDoc;

struct BearerAuth;

impl Modify for BearerAuth {
    fn modify(&self, openapi: &mut utoipa::openapi::OpenApi) {
        let components = openapi.components.get_or_insert_with(Default::default);
        let mut http = Http::new(HttpAuthScheme::Bearer);
        http.description = Some(
            "An API key from SKYPLAN_API_KEYS / --api-keys-file (only when the server has keys configured)".into(),
        );
        components.add_security_scheme("bearer", SecurityScheme::Http(http));
    }
}

/// Sets `keyword: value` on the schema at `path` (object keys) if it exists.
fn set(doc: &mut Value, path: &[&str], keyword: &str, value: Value) {
    let mut node = &mut *doc;
    for p in path {
        match node.get_mut(*p) {
            Some(n) => node = n,
            None => {
                debug_assert!(false, "OpenAPI path {path:?} missing");
                return;
            }
        }
    }
    if let Some(obj) = node.as_object_mut() {
        obj.insert(keyword.to_string(), value);
    }
}

/// The `oneOf` member of schema `name` whose `type` property is the constant `tag`.
fn tagged_variant<'a>(doc: &'a mut Value, name: &str, tag: &str) -> Option<&'a mut Value> {
    let variants = doc
        .pointer_mut(&format!("/components/schemas/{name}/oneOf"))?
        .as_array_mut()?;
    variants.iter_mut().find(|v| {
        let t = &v["properties"]["type"];
        t["enum"]
            .as_array()
            .is_some_and(|e| e.len() == 1 && e[0] == tag)
            || t["const"] == tag
    })
}

/// Adds the constraints the validation of core part 1 enforces
/// (`skyplan_core::map::validate`): finite numbers of magnitude at most
/// `MAX_COORDINATE`, a non-blank name of at most `MAX_NAME_CHARS` characters
/// without control characters, positive resolution and radius, at least 3
/// polygon vertices and 1 curve segment, at most `MAX_OBSTACLE_VERTICES` of
/// either, |sweep| ≤ 2π, no unknown fields.
fn add_constraints(doc: &mut Value) {
    use skyplan_core::map::{MAX_COORDINATE, MAX_NAME_CHARS, MAX_OBSTACLE_VERTICES};
    let limit = json!(MAX_COORDINATE);
    let neg_limit = json!(-MAX_COORDINATE);
    set(
        doc,
        &["components", "schemas", "Coord", "items"],
        "minimum",
        neg_limit.clone(),
    );
    set(
        doc,
        &["components", "schemas", "Coord", "items"],
        "maximum",
        limit.clone(),
    );

    let map = ["components", "schemas", "MapSpec", "properties"];
    let at = |k: &'static str| -> Vec<&'static str> { [&map[..], &[k]].concat() };
    set(doc, &at("resolution"), "exclusiveMinimum", json!(0));
    set(doc, &at("resolution"), "maximum", limit.clone());
    set(doc, &at("name"), "minLength", json!(1));
    set(doc, &at("name"), "maxLength", json!(MAX_NAME_CHARS));
    // Not blank, no control characters (Rust's char::is_control: C0, DEL, C1).
    set(
        doc,
        &at("name"),
        "pattern",
        json!("^[^\\u0000-\\u001f\\u007f-\\u009f]*[^\\s\\u0000-\\u001f\\u007f-\\u009f][^\\u0000-\\u001f\\u007f-\\u009f]*$"),
    );
    set(
        doc,
        &at("bounds"),
        "description",
        json!("The rectangle the map covers; max must exceed min on both axes, and the grid (ceil(width / resolution) × ceil(height / resolution)) must not exceed the server's --max-cells (25 000 000 by default)"),
    );
    for tag in ["polygon", "circle", "curve"] {
        if let Some(v) = tagged_variant(doc, "Obstacle", tag) {
            set(v, &[], "additionalProperties", json!(false));
        }
    }
    if let Some(v) = tagged_variant(doc, "Obstacle", "polygon") {
        set(v, &["properties", "vertices"], "minItems", json!(3));
        set(
            v,
            &["properties", "vertices"],
            "maxItems",
            json!(MAX_OBSTACLE_VERTICES),
        );
    }
    if let Some(v) = tagged_variant(doc, "Obstacle", "circle") {
        set(v, &["properties", "radius"], "exclusiveMinimum", json!(0));
        set(v, &["properties", "radius"], "maximum", limit.clone());
    }
    if let Some(v) = tagged_variant(doc, "Obstacle", "curve") {
        set(v, &["properties", "segments"], "minItems", json!(1));
        set(
            v,
            &["properties", "segments"],
            "maxItems",
            json!(MAX_OBSTACLE_VERTICES),
        );
    }
    // CurveSegment is externally tagged: exactly one key per segment.
    if let Some(variants) = doc
        .pointer_mut("/components/schemas/CurveSegment/oneOf")
        .and_then(Value::as_array_mut)
    {
        for v in variants {
            set(v, &[], "additionalProperties", json!(false));
            if v["properties"]["arc"].is_object() {
                set(
                    v,
                    &["properties", "arc"],
                    "additionalProperties",
                    json!(false),
                );
                let sweep = ["properties", "arc", "properties", "sweep"];
                set(v, &sweep, "minimum", json!(-std::f64::consts::TAU));
                set(v, &sweep, "maximum", json!(std::f64::consts::TAU));
                set(v, &sweep, "not", json!({"const": 0}));
            }
        }
    }
}

/// The OpenAPI document with the validation constraints added.
pub fn spec() -> Value {
    let mut doc = serde_json::to_value(ApiDoc::openapi()).expect("the OpenAPI document serializes");
    add_constraints(&mut doc);
    doc
}

/// [`spec`] as compact JSON, built once.
pub fn spec_json() -> &'static str {
    static JSON: OnceLock<String> = OnceLock::new();
    JSON.get_or_init(|| spec().to_string())
}

/// [`spec`] as pretty JSON with a trailing newline: what `skyplan openapi` prints.
pub fn spec_pretty() -> String {
    let mut s = serde_json::to_string_pretty(&spec()).expect("the OpenAPI document serializes");
    s.push('\n');
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn info_version_is_the_package_version() {
        assert_eq!(API_VERSION, env!("CARGO_PKG_VERSION"));
        assert_eq!(spec()["info"]["version"], API_VERSION);
        assert_eq!(spec()["info"]["license"]["name"], env!("CARGO_PKG_LICENSE"));
    }

    #[test]
    fn documents_every_route_of_the_service() {
        let doc = spec();
        for (path, method) in [
            ("/maps", "post"),
            ("/maps", "get"),
            ("/maps/{id}", "get"),
            ("/maps/{id}", "delete"),
            ("/maps/{id}/grid", "get"),
            ("/plan/global", "post"),
            ("/healthz", "get"),
            ("/readyz", "get"),
            ("/metrics", "get"),
            ("/openapi.json", "get"),
        ] {
            assert!(
                doc["paths"][path][method].is_object(),
                "{method} {path} missing"
            );
        }
    }

    #[test]
    fn adds_the_validation_constraints_to_the_core_schemas() {
        let mut doc = spec();
        assert_eq!(
            doc["components"]["schemas"]["MapSpec"]["properties"]["resolution"]["exclusiveMinimum"],
            json!(0)
        );
        let polygon = tagged_variant(&mut doc, "Obstacle", "polygon").unwrap();
        assert_eq!(polygon["properties"]["vertices"]["minItems"], json!(3));
        let circle = tagged_variant(&mut doc, "Obstacle", "circle").unwrap();
        assert_eq!(circle["properties"]["radius"]["exclusiveMinimum"], json!(0));
    }

    #[test]
    fn examples_are_real_requests_and_responses() {
        use skyplan_core::map::MapSpec;
        let doc = spec();
        let json_of = |v: &Value| v["content"]["application/json"]["example"].clone();
        let map: MapSpec =
            serde_json::from_value(json_of(&doc["paths"]["/maps"]["post"]["requestBody"])).unwrap();
        let created: crate::maps::MapDetail =
            serde_json::from_value(json_of(&doc["paths"]["/maps"]["post"]["responses"]["201"]))
                .unwrap();
        assert_eq!(created.original, map);
        // The example id is the id the open service gives the example map.
        let normalized = serde_json::to_string(&map).unwrap();
        let id = crate::maps::map_id(&crate::auth::Owner::anonymous(), &normalized);
        assert_eq!(created.id, id);
        let page: crate::maps::MapPage =
            serde_json::from_value(json_of(&doc["paths"]["/maps"]["get"]["responses"]["200"]))
                .unwrap();
        assert_eq!(page.items[0].id, id);
        let body: crate::plan::GlobalPlanBody = serde_json::from_value(
            doc["components"]["schemas"]["GlobalPlanBody"]["example"].clone(),
        )
        .unwrap();
        assert_eq!(body.map_id, id);
        let plan: skyplan_core::plan::Plan = serde_json::from_value(json_of(
            &doc["paths"]["/plan/global"]["post"]["responses"]["200"],
        ))
        .unwrap();
        assert_eq!(plan.path.first(), Some(&body.start));
        assert_eq!(plan.path.last(), Some(&body.goal));
    }

    #[test]
    fn error_responses_are_problem_json() {
        let doc = spec();
        for (path, item) in doc["paths"].as_object().unwrap() {
            for (method, op) in item.as_object().unwrap() {
                for (status, resp) in op["responses"].as_object().unwrap() {
                    if status.starts_with('4') || status.starts_with('5') {
                        assert!(
                            resp["content"]["application/problem+json"].is_object(),
                            "{method} {path} {status} is not problem+json"
                        );
                    }
                }
            }
        }
    }
}
