//! Request bodies as JSON: proto3 JSON parsers accept both a field's proto name
//! (`grip_force_limit`) and its lowerCamelCase form (`gripForceLimit`), so object keys are
//! converted camelCase → snake_case (keys only, never values) before the core types, which
//! keep `deny_unknown_fields`, deserialise them. Errors name the offending field as a JSON
//! path and, when the body was read as sent, its line and column.

use crate::service::ServiceError;
use serde::de::DeserializeOwned;
use serde_json::{Map, Value};

/// `gripForceLimit` → `grip_force_limit`; `None` when `key` is not lowerCamelCase (already
/// snake_case, or not starting with a lowercase letter: left alone).
pub fn snake_case_key(key: &str) -> Option<String> {
    let first = key.chars().next()?;
    if !first.is_ascii_lowercase() || !key.bytes().any(|b| b.is_ascii_uppercase()) {
        return None;
    }
    let mut out = String::with_capacity(key.len() + 4);
    for c in key.chars() {
        if c.is_ascii_uppercase() {
            if !out.ends_with('_') {
                out.push('_');
            }
            out.push(c.to_ascii_lowercase());
        } else {
            out.push(c);
        }
    }
    Some(out)
}

/// Two keys of one object that name the same field (`meshId` and `mesh_id`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DuplicateKey {
    /// JSON path of the object holding them (`` for the root).
    pub path: String,
    /// The field they both name.
    pub field: String,
}

/// Converts every object key of `value` from lowerCamelCase to snake_case, recursively
/// (inside arrays too). Values are never changed. Returns the converted value and whether
/// any key changed.
///
/// # Errors
/// [`DuplicateKey`] when an object gives one field under both spellings.
pub fn snake_case_keys(value: Value) -> Result<(Value, bool), DuplicateKey> {
    let mut changed = false;
    let v = convert(value, &mut String::new(), &mut changed)?;
    Ok((v, changed))
}

fn convert(value: Value, path: &mut String, changed: &mut bool) -> Result<Value, DuplicateKey> {
    match value {
        Value::Object(fields) => {
            let mut out = Map::with_capacity(fields.len());
            for (k, v) in fields {
                let key = match snake_case_key(&k) {
                    Some(s) => {
                        *changed = true;
                        s
                    }
                    None => k,
                };
                let len = path.len();
                if !path.is_empty() {
                    path.push('.');
                }
                path.push_str(&key);
                let v = convert(v, path, changed)?;
                path.truncate(len);
                if out.contains_key(&key) {
                    return Err(DuplicateKey {
                        path: path.clone(),
                        field: key,
                    });
                }
                out.insert(key, v);
            }
            Ok(Value::Object(out))
        }
        Value::Array(items) => {
            let mut out = Vec::with_capacity(items.len());
            for (i, v) in items.into_iter().enumerate() {
                let len = path.len();
                path.push_str(&format!("[{i}]"));
                out.push(convert(v, path, changed)?);
                path.truncate(len);
            }
            Ok(Value::Array(out))
        }
        other => Ok(other),
    }
}

/// What a linear scan of a JSON text finds before it is parsed (brackets and commas inside
/// strings do not count).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct JsonShape {
    /// The deepest nesting of arrays and objects (containers deeper than the scan's
    /// `max_depth` count here, but not in `values` and `longest_array`).
    pub depth: usize,
    /// The values (scalars, arrays, objects; an object's member counts once), counted as
    /// the separators and openings that delimit them: exact for a well-formed text.
    pub values: usize,
    /// The most elements of one array.
    pub longest_array: usize,
}

/// Scans `bytes` once, allocating at most `max_depth + 1` counters: refuses a deep, huge or
/// long body before the parser builds anything. A container of `n` elements (or members)
/// has `n - 1` commas; the values are the document itself plus every container's elements.
pub fn json_shape(bytes: &[u8], max_depth: usize) -> JsonShape {
    // Per open container: its commas so far, whether it holds an element yet, whether it is
    // an array.
    let mut open: Vec<(usize, bool, bool)> = Vec::new();
    let (mut depth, mut deepest, mut values, mut longest) = (0usize, 0usize, 0usize, 0usize);
    let (mut in_string, mut escaped) = (false, false);
    let mut any = false;
    for &b in bytes {
        if in_string {
            if escaped {
                escaped = false;
            } else if b == b'\\' {
                escaped = true;
            } else if b == b'"' {
                in_string = false;
            }
            continue;
        }
        if b.is_ascii_whitespace() {
            continue;
        }
        any = true;
        if !matches!(b, b']' | b'}') && depth <= max_depth {
            if let Some(top) = open.last_mut() {
                top.1 = true;
            }
        }
        match b {
            b'"' => in_string = true,
            b'[' | b'{' => {
                depth += 1;
                deepest = deepest.max(depth);
                if depth <= max_depth {
                    open.push((0, false, b == b'['));
                }
            }
            b']' | b'}' => {
                if depth <= max_depth {
                    if let Some((commas, held, is_array)) = open.pop() {
                        let elements = if held { commas + 1 } else { 0 };
                        values += elements;
                        if is_array {
                            longest = longest.max(elements);
                        }
                    }
                }
                depth = depth.saturating_sub(1);
            }
            b',' if depth <= max_depth => {
                if let Some(top) = open.last_mut() {
                    top.0 += 1;
                }
            }
            _ => {}
        }
    }
    JsonShape {
        depth: deepest,
        values: values + usize::from(any),
        longest_array: longest,
    }
}

/// [`from_body_limited`] with the default limits.
pub fn from_body<T: DeserializeOwned>(bytes: &[u8]) -> Result<T, ServiceError> {
    from_body_limited(bytes, &crate::service::RequestLimits::default())
}

/// Parses a request body into `T`: an empty body is `{}` (every field at its default);
/// lowerCamelCase keys are accepted. Errors are [`ServiceError::InvalidArgument`] whose
/// field is the JSON path of the offending value (`body` for the document itself), or
/// [`ServiceError::TooLarge`], checked by [`json_shape`] before anything is parsed: a body
/// nested deeper than `max_json_depth`, an array longer than `max_grasps_per_request` (the
/// longest list any request holds), or more values than
/// [`RequestLimits::max_json_values`](crate::service::RequestLimits::max_json_values). The
/// memory of a parse is so bounded by the limits, not by the body's shape.
pub fn from_body_limited<T: DeserializeOwned>(
    bytes: &[u8],
    limits: &crate::service::RequestLimits,
) -> Result<T, ServiceError> {
    let bytes: &[u8] = if bytes.iter().all(u8::is_ascii_whitespace) {
        b"{}"
    } else {
        bytes
    };
    let shape = json_shape(bytes, limits.max_json_depth);
    let too_large = |limit: &str, value: usize, max: usize| ServiceError::TooLarge {
        limit: limit.into(),
        value: value as u64,
        max: max as u64,
    };
    if shape.depth > limits.max_json_depth {
        return Err(too_large(
            "max_json_depth",
            shape.depth,
            limits.max_json_depth,
        ));
    }
    if shape.longest_array > limits.max_grasps_per_request {
        return Err(too_large(
            "max_grasps_per_request",
            shape.longest_array,
            limits.max_grasps_per_request,
        ));
    }
    if shape.values > limits.max_json_values() {
        return Err(too_large(
            "max_json_values",
            shape.values,
            limits.max_json_values(),
        ));
    }
    let value: Value = serde_json::from_slice(bytes)
        .map_err(|e| ServiceError::invalid("body", format!("the body is not valid JSON: {e}")))?;
    let (converted, changed) = snake_case_keys(value).map_err(|d| {
        let field = if d.path.is_empty() {
            d.field.clone()
        } else {
            format!("{}.{}", d.path, d.field)
        };
        ServiceError::invalid(
            field,
            format!(
                "`{}` is given twice (as its snake_case and its lowerCamelCase name); give it once",
                d.field
            ),
        )
    })?;
    let result = if changed {
        // Keys were renamed: read the converted document (positions would not match the
        // body as sent, so the error names the field path only).
        serde_path_to_error::deserialize::<_, T>(converted)
    } else {
        // Read the body as sent, so errors carry its line and column.
        let mut de = serde_json::Deserializer::from_slice(bytes);
        serde_path_to_error::deserialize::<_, T>(&mut de)
    };
    result.map_err(|e| {
        let path = e.path().to_string();
        let field = if path == "." || path.is_empty() {
            "body".to_string()
        } else {
            path
        };
        ServiceError::invalid(field, e.into_inner().to_string())
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    /// The values, depth and longest array of a parsed document, counted on the tree.
    fn shape_of(v: &Value, depth: usize, out: &mut JsonShape) {
        out.values += 1;
        out.depth = out
            .depth
            .max(depth + usize::from(v.is_array() || v.is_object()));
        match v {
            Value::Array(a) => {
                out.longest_array = out.longest_array.max(a.len());
                a.iter().for_each(|x| shape_of(x, depth + 1, out));
            }
            Value::Object(m) => m.values().for_each(|x| shape_of(x, depth + 1, out)),
            _ => {}
        }
    }

    #[test]
    fn the_scan_counts_what_the_parser_builds_and_ignores_strings() {
        let docs = [
            "{}",
            "[]",
            "1",
            " true ",
            r#""a,[b]""#,
            r#"{"a": [[1], {"b": []}]}"#,
            r#"{"a": "[[[[{{{\"[[,,", "b": [1, -2.5e3, null, false, "x,y"], "c": {}}"#,
            r#"{"grasps": [{"tip_pose": [[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]], "opening": 0.05}, {"contacts": [[0,0,0],[1,0,0]]}], "settings": {"metrics": ["force_closure"], "mu": 0.5}}"#,
            "[[], [[]], [1, [2, 3, [4]]]]",
        ];
        for d in docs {
            let v: Value = serde_json::from_str(d).unwrap();
            let mut want = JsonShape {
                depth: 0,
                values: 0,
                longest_array: 0,
            };
            shape_of(&v, 0, &mut want);
            assert_eq!(json_shape(d.as_bytes(), 64), want, "{d}");
        }
        let deep = format!("{}{}", "[".repeat(100), "]".repeat(100));
        assert_eq!(
            json_shape(deep.as_bytes(), 64).depth,
            100,
            "the true depth, past the limit too"
        );
        let e = from_body::<serde_json::Value>(deep.as_bytes()).unwrap_err();
        assert_eq!(e.kind(), crate::service::ErrorKind::TooLarge);
        assert!(e.to_string().contains("max_json_depth"), "{e}");
    }

    #[test]
    fn long_arrays_and_many_values_are_refused_before_parsing() {
        let limits = crate::service::RequestLimits {
            max_grasps_per_request: 10,
            ..Default::default()
        };
        let grasps = |n: usize| {
            let one = r#"{"contacts": [[0,0,0],[1,0,0]]}"#;
            format!(r#"{{"grasps": [{}]}}"#, vec![one; n].join(","))
        };
        assert!(
            from_body_limited::<crate::service::ScoreRequest>(grasps(10).as_bytes(), &limits)
                .is_ok()
        );
        let e = from_body_limited::<crate::service::ScoreRequest>(grasps(11).as_bytes(), &limits)
            .unwrap_err();
        assert_eq!(e.kind(), crate::service::ErrorKind::TooLarge);
        assert!(e.to_string().contains("max_grasps_per_request"), "{e}");
        // Many values in short arrays: 10^4 numbers in arrays of 10, 4 deep.
        let mut nested = "0".to_string();
        for _ in 0..4 {
            nested = format!("[{}]", [nested.as_str(); 10].join(","));
        }
        let shape = json_shape(nested.as_bytes(), 64);
        assert_eq!(
            (shape.values, shape.longest_array, shape.depth),
            (11_111, 10, 4)
        );
        assert!(shape.values > limits.max_json_values());
        let e = from_body_limited::<serde_json::Value>(nested.as_bytes(), &limits).unwrap_err();
        assert!(e.to_string().contains("max_json_values"), "{e}");
    }

    #[test]
    fn keys_to_snake_case() {
        assert_eq!(
            snake_case_key("gripForceLimit").as_deref(),
            Some("grip_force_limit")
        );
        assert_eq!(
            snake_case_key("approachDTheta").as_deref(),
            Some("approach_d_theta")
        );
        assert_eq!(snake_case_key("meshId").as_deref(), Some("mesh_id"));
        assert_eq!(
            snake_case_key("grip_forceLimit").as_deref(),
            Some("grip_force_limit")
        );
        assert_eq!(snake_case_key("mesh_id"), None);
        assert_eq!(snake_case_key("mu"), None);
        assert_eq!(snake_case_key("ci95"), None);
        assert_eq!(snake_case_key("Name"), None);
        assert_eq!(snake_case_key(""), None);
        assert_eq!(snake_case_key("_private"), None);
    }

    #[test]
    fn converts_keys_recursively_never_values() {
        let v = json!({
            "meshId": "someValueInCamelCase",
            "grasps": [{"tipPose": [[1, 0], [0, 1]], "opening": 0.05}],
            "settings": {"gripForceLimit": 30, "metrics": ["forceClosure"], "gripper": {"maxGripForce": 20}},
            "already_snake": {"x": null}
        });
        let (out, changed) = snake_case_keys(v).unwrap();
        assert!(changed);
        assert_eq!(
            out,
            json!({
                "mesh_id": "someValueInCamelCase",
                "grasps": [{"tip_pose": [[1, 0], [0, 1]], "opening": 0.05}],
                "settings": {"grip_force_limit": 30, "metrics": ["forceClosure"], "gripper": {"max_grip_force": 20}},
                "already_snake": {"x": null}
            })
        );
        let (same, changed) = snake_case_keys(json!({"a_b": [{"c": 1}], "d": "eF"})).unwrap();
        assert!(!changed);
        assert_eq!(same, json!({"a_b": [{"c": 1}], "d": "eF"}));
    }

    #[test]
    fn both_spellings_of_one_field_are_rejected() {
        let e = snake_case_keys(json!({"settings": {"gripForceLimit": 1, "grip_force_limit": 2}}))
            .unwrap_err();
        assert_eq!(e.path, "settings");
        assert_eq!(e.field, "grip_force_limit");
        let e = from_body::<graspd_core::planner::PlanRequest>(
            br#"{"topK": 1, "top": 1, "nmsAngle": 0.1, "nms_angle": 0.2}"#,
        )
        .unwrap_err();
        assert_eq!(e.field(), Some("nms_angle"));
    }

    #[test]
    fn errors_name_the_field_and_the_position() {
        let body = br#"{
  "grasps": [{"contacts": [[0, 0, 0], [1, 0, 0]]}],
  "settings": {"mu": 0.5, "muu": 1}
}"#;
        let e = from_body::<crate::service::ScoreRequest>(body).unwrap_err();
        let msg = e.to_string();
        assert!(msg.contains("unknown field `muu`"), "{msg}");
        assert!(msg.contains("line 3"), "{msg}");
        assert_eq!(e.field(), Some("settings.muu"), "{msg}");

        let e = from_body::<crate::service::ScoreRequest>(br#"{"settings": {"mu": "high"}}"#)
            .unwrap_err();
        assert_eq!(e.field(), Some("settings.mu"), "{e}");
        assert!(e.to_string().contains("column"), "{e}");

        // camelCase keys: the converted document is read, the path still names the field.
        let e =
            from_body::<crate::service::ScoreRequest>(br#"{"settings": {"gripForceLimit": "x"}}"#)
                .unwrap_err();
        assert_eq!(e.field(), Some("settings.grip_force_limit"), "{e}");

        let e = from_body::<graspd_core::planner::PlanRequest>(b"{\"top\": 5,}").unwrap_err();
        assert_eq!(e.field(), Some("body"));
        assert!(e.to_string().contains("line 1 column"), "{e}");
    }

    #[test]
    fn empty_body_is_all_defaults_and_camel_case_equals_snake_case() {
        let p: graspd_core::planner::PlanRequest = from_body(b"").unwrap();
        assert_eq!(p, graspd_core::planner::PlanRequest::default());
        let a: graspd_core::planner::PlanRequest = from_body(
            br#"{"nmsDistance": 0.02, "attemptsPerCandidate": 7, "score": {"rfcMode": "pose"}}"#,
        )
        .unwrap();
        let b: graspd_core::planner::PlanRequest =
            from_body(br#"{"nms_distance": 0.02, "attempts_per_candidate": 7, "score": {"rfc_mode": "pose"}}"#)
                .unwrap();
        assert_eq!(a, b);
        assert_ne!(a, graspd_core::planner::PlanRequest::default());
    }
}
