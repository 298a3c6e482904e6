//! Down-converts an OpenAPI 3.1 document (what utoipa 5 emits) to OpenAPI 3.0
//! (what progenitor reads), as a plain `serde_json::Value` transform.
//!
//! Used by this crate's build script and unit-tested here. It rewrites only
//! the 3.1-isms utoipa produces:
//! - `openapi: 3.1.x` → `3.0.3`;
//! - `type: [T, "null"]` → `type: T, nullable: true`;
//! - `oneOf`/`anyOf` with a `{type: "null"}` member → the remaining member
//!   (wrapped in `allOf` when it is a `$ref`) with `nullable: true`;
//! - `const: v` → `enum: [v]`;
//! - `examples: [..]` inside schemas → `example: first`;
//! - numeric `exclusiveMinimum`/`exclusiveMaximum` → `minimum`/`maximum` plus the 3.0 boolean;
//! - `application/problem+json` bodies are offered to progenitor as
//!   `application/json` (it only decodes JSON media types by that name, and a
//!   problem document *is* JSON), so error responses decode into the typed
//!   `Problem` through the client's `Error::ErrorResponse`;
//! - 3.1-only keywords (`$schema`, `contentMediaType`, `contentEncoding`,
//!   `license.identifier`, `propertyNames`, `prefixItems`) are dropped.

use serde_json::{Map, Value};

/// Converts a whole document.
pub fn convert(mut doc: Value) -> Value {
    if let Some(obj) = doc.as_object_mut() {
        obj.insert("openapi".into(), Value::String("3.0.3".into()));
        if let Some(info) = obj.get_mut("info").and_then(Value::as_object_mut) {
            if let Some(lic) = info.get_mut("license").and_then(Value::as_object_mut) {
                lic.remove("identifier");
            }
        }
        if let Some(components) = obj.get_mut("components").and_then(Value::as_object_mut) {
            if let Some(schemas) = components.get_mut("schemas").and_then(Value::as_object_mut) {
                for s in schemas.values_mut() {
                    convert_schema(s);
                }
            }
            for section in ["responses", "requestBodies", "parameters", "headers"] {
                if let Some(items) = components.get_mut(section).and_then(Value::as_object_mut) {
                    for item in items.values_mut() {
                        convert_holder(item);
                    }
                }
            }
        }
        if let Some(paths) = obj.get_mut("paths").and_then(Value::as_object_mut) {
            for item in paths.values_mut() {
                convert_holder(item);
            }
        }
    }
    doc
}

/// Walks a non-schema object (path item, operation, response, ...) and
/// converts every `schema` found in it.
fn convert_holder(v: &mut Value) {
    match v {
        Value::Object(map) => {
            if let Some(Value::Object(content)) = map.get_mut("content") {
                if !content.contains_key("application/json") {
                    if let Some(problem) = content.remove("application/problem+json") {
                        content.insert("application/json".into(), problem);
                    }
                }
            }
            for (k, child) in map.iter_mut() {
                if k == "schema" {
                    convert_schema(child);
                } else {
                    convert_holder(child);
                }
            }
        }
        Value::Array(items) => items.iter_mut().for_each(convert_holder),
        _ => {}
    }
}

fn is_null_schema(v: &Value) -> bool {
    v.get("type").and_then(Value::as_str) == Some("null")
}

/// Converts one schema object, recursively.
pub fn convert_schema(v: &mut Value) {
    let Value::Object(map) = v else { return };

    // type: [T, "null"]
    if let Some(Value::Array(types)) = map.get("type").cloned() {
        let non_null: Vec<Value> = types
            .iter()
            .filter(|t| t.as_str() != Some("null"))
            .cloned()
            .collect();
        let nullable = non_null.len() < types.len();
        match non_null.len() {
            0 => {
                map.remove("type");
            }
            1 => {
                map.insert("type".into(), non_null[0].clone());
            }
            _ => {
                // Several non-null types: 3.0 needs a oneOf.
                map.remove("type");
                let alts = non_null
                    .into_iter()
                    .map(|t| Value::Object(Map::from_iter([("type".to_string(), t)])))
                    .collect();
                map.insert("oneOf".into(), Value::Array(alts));
            }
        }
        if nullable {
            map.insert("nullable".into(), Value::Bool(true));
        }
    }

    // oneOf / anyOf with a null member
    for key in ["oneOf", "anyOf"] {
        if let Some(Value::Array(alts)) = map.get(key).cloned() {
            let non_null: Vec<Value> = alts
                .iter()
                .filter(|a| !is_null_schema(a))
                .cloned()
                .collect();
            if non_null.len() < alts.len() {
                map.remove(key);
                map.insert("nullable".into(), Value::Bool(true));
                if non_null.len() == 1 {
                    let only = non_null.into_iter().next().unwrap();
                    if only.get("$ref").is_some() {
                        map.insert("allOf".into(), Value::Array(vec![only]));
                    } else if let Value::Object(inner) = only {
                        for (k, val) in inner {
                            map.entry(k).or_insert(val);
                        }
                    }
                } else if !non_null.is_empty() {
                    map.insert(key.into(), Value::Array(non_null));
                }
            }
        }
    }

    if let Some(c) = map.remove("const") {
        map.insert("enum".into(), Value::Array(vec![c]));
    }
    if let Some(Value::Array(ex)) = map.remove("examples") {
        if let Some(first) = ex.into_iter().next() {
            map.entry("example").or_insert(first);
        }
    }
    for (excl, bound) in [
        ("exclusiveMinimum", "minimum"),
        ("exclusiveMaximum", "maximum"),
    ] {
        if let Some(n) = map.get(excl).filter(|v| v.is_number()).cloned() {
            map.insert(bound.into(), n);
            map.insert(excl.into(), Value::Bool(true));
        }
    }
    for drop in [
        "$schema",
        "contentMediaType",
        "contentEncoding",
        "propertyNames",
        "prefixItems",
    ] {
        map.remove(drop);
    }
    // A `$ref` with siblings is not allowed in 3.0: wrap it.
    if map.contains_key("$ref") && map.len() > 1 {
        let r = map.remove("$ref").unwrap();
        let mut wrapped = Map::new();
        wrapped.insert("$ref".into(), r);
        let mut all = vec![Value::Object(wrapped)];
        if let Some(Value::Array(existing)) = map.remove("allOf") {
            all.extend(existing);
        }
        map.insert("allOf".into(), Value::Array(all));
    }

    // Recurse into sub-schemas.
    for key in ["items", "not", "additionalProperties"] {
        if let Some(child) = map.get_mut(key) {
            convert_schema(child);
        }
    }
    for key in ["allOf", "oneOf", "anyOf"] {
        if let Some(Value::Array(children)) = map.get_mut(key) {
            children.iter_mut().for_each(convert_schema);
        }
    }
    if let Some(Value::Object(props)) = map.get_mut("properties") {
        props.values_mut().for_each(convert_schema);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn type_array_with_null_becomes_nullable() {
        let mut s = json!({"type": ["number", "null"], "format": "double"});
        convert_schema(&mut s);
        assert_eq!(
            s,
            json!({"type": "number", "format": "double", "nullable": true})
        );
    }

    #[test]
    fn one_of_null_and_ref_becomes_nullable_all_of() {
        let mut s = json!({"oneOf": [{"type": "null"}, {"$ref": "#/components/schemas/Pose"}]});
        convert_schema(&mut s);
        assert_eq!(
            s,
            json!({"nullable": true, "allOf": [{"$ref": "#/components/schemas/Pose"}]})
        );
    }

    #[test]
    fn const_becomes_single_enum_and_examples_become_example() {
        let mut s = json!({"type": "string", "const": "tick", "examples": ["tick", "x"]});
        convert_schema(&mut s);
        assert_eq!(
            s,
            json!({"type": "string", "enum": ["tick"], "example": "tick"})
        );
    }

    #[test]
    fn numeric_exclusive_bounds_become_booleans() {
        let mut s = json!({"type": "number", "exclusiveMinimum": 0.0});
        convert_schema(&mut s);
        assert_eq!(
            s,
            json!({"type": "number", "minimum": 0.0, "exclusiveMinimum": true})
        );
    }

    #[test]
    fn ref_with_siblings_is_wrapped() {
        let mut s = json!({"$ref": "#/components/schemas/A", "description": "d"});
        convert_schema(&mut s);
        assert_eq!(
            s,
            json!({"allOf": [{"$ref": "#/components/schemas/A"}], "description": "d"})
        );
    }

    #[test]
    fn problem_json_bodies_are_offered_as_json() {
        let doc = json!({"openapi": "3.1.0", "paths": {"/x": {"get": {"responses": {"404": {"description": "nf",
            "content": {"application/problem+json": {"schema": {"$ref": "#/components/schemas/Problem"}}}}}}}}});
        let out = convert(doc);
        let content = &out["paths"]["/x"]["get"]["responses"]["404"]["content"];
        assert!(content.get("application/problem+json").is_none());
        assert_eq!(
            content["application/json"]["schema"]["$ref"],
            "#/components/schemas/Problem"
        );
    }

    #[test]
    fn nested_schemas_in_paths_and_components_are_converted() {
        let doc = json!({
            "openapi": "3.1.0",
            "info": {"title": "t", "version": "1", "license": {"name": "MIT", "identifier": "MIT"}},
            "paths": {"/x": {"get": {"responses": {"200": {"description": "ok",
                "content": {"application/json": {"schema": {"type": "array", "items": {"type": ["integer", "null"]}}}}}}}}},
            "components": {"schemas": {"A": {"type": "object", "properties": {"b": {"type": ["string", "null"]}}}}}
        });
        let out = convert(doc);
        assert_eq!(out["openapi"], "3.0.3");
        assert!(out["info"]["license"].get("identifier").is_none());
        let item = &out["paths"]["/x"]["get"]["responses"]["200"]["content"]["application/json"]
            ["schema"]["items"];
        assert_eq!(item, &json!({"type": "integer", "nullable": true}));
        assert_eq!(
            out["components"]["schemas"]["A"]["properties"]["b"],
            json!({"type": "string", "nullable": true})
        );
    }
}
