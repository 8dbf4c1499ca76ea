//! The web viewer: `GET /` (the page) and `GET /ui/{file}` (its script, style and the
//! vendored three.js), embedded in the binary at build time from `ui/`, so the page needs
//! neither the network nor files next to the binary.
//!
//! The page is static and carries no data, so it needs no API key (like the probes); the
//! API calls it makes send the key the user types into it. Every asset is served with a
//! strong `ETag` (revalidated with `If-None-Match`), `Cache-Control: no-cache` and a
//! Content-Security-Policy that allows only this origin's scripts, styles and API.

use axum::http::{header, HeaderMap, HeaderValue, StatusCode, Uri};
use axum::response::{IntoResponse, Response};
use std::sync::LazyLock;

/// One embedded file.
struct Asset {
    /// The path it is served at.
    path: &'static str,
    /// Its `Content-Type`.
    media_type: &'static str,
    /// Its bytes.
    body: &'static [u8],
}

/// The viewer's files.
const ASSETS: &[Asset] = &[
    Asset {
        path: "/",
        media_type: "text/html; charset=utf-8",
        body: include_bytes!("../../ui/src/index.html"),
    },
    Asset {
        path: "/ui/viewer.js",
        media_type: "text/javascript; charset=utf-8",
        body: include_bytes!("../../ui/src/viewer.js"),
    },
    Asset {
        path: "/ui/viewer.css",
        media_type: "text/css; charset=utf-8",
        body: include_bytes!("../../ui/src/viewer.css"),
    },
    Asset {
        path: "/ui/three.min.js",
        media_type: "text/javascript; charset=utf-8",
        body: include_bytes!("../../ui/vendor/three.min.js"),
    },
    Asset {
        path: "/ui/three.LICENSE.txt",
        media_type: "text/plain; charset=utf-8",
        body: include_bytes!("../../ui/vendor/three.LICENSE.txt"),
    },
];

/// The assets' entity tags: a BLAKE3 digest of each body, computed once.
static ETAGS: LazyLock<Vec<HeaderValue>> = LazyLock::new(|| {
    ASSETS
        .iter()
        .map(|a| {
            let hex = blake3::hash(a.body).to_hex();
            HeaderValue::from_str(&format!("\"{}\"", &hex[..32])).expect("hex is a header value")
        })
        .collect()
});

/// What the page may load: its own origin only (the API included); `blob:` for the plan
/// downloads.
const CONTENT_SECURITY_POLICY: &str = "default-src 'none'; script-src 'self'; \
    style-src 'self'; img-src 'self' data: blob:; connect-src 'self'; \
    base-uri 'none'; form-action 'none'; frame-ancestors 'none'";

/// Whether `path` is one of the viewer's (`/` or under `/ui/`): the auth layer lets these
/// through without a key.
pub fn is_viewer_path(path: &str) -> bool {
    path == "/" || path.starts_with("/ui/")
}

/// `GET /` and `GET /ui/{file}`.
pub async fn asset(uri: Uri, headers: HeaderMap) -> Response {
    let Some(k) = ASSETS.iter().position(|a| a.path == uri.path()) else {
        return super::problem::Problem::no_route(&axum::http::Method::GET, uri.path())
            .into_response();
    };
    let (asset, etag) = (&ASSETS[k], &ETAGS[k]);
    let fresh = headers
        .get_all(header::IF_NONE_MATCH)
        .iter()
        .filter_map(|v| v.to_str().ok())
        .flat_map(|v| v.split(','))
        .any(|t| t.trim() == etag.to_str().unwrap_or_default() || t.trim() == "*");
    let mut response = if fresh {
        StatusCode::NOT_MODIFIED.into_response()
    } else {
        asset.body.into_response()
    };
    let h = response.headers_mut();
    h.insert(
        header::CONTENT_TYPE,
        HeaderValue::from_static(asset.media_type),
    );
    h.insert(header::ETAG, etag.clone());
    h.insert(header::CACHE_CONTROL, HeaderValue::from_static("no-cache"));
    h.insert(
        header::X_CONTENT_TYPE_OPTIONS,
        HeaderValue::from_static("nosniff"),
    );
    h.insert(
        header::CONTENT_SECURITY_POLICY,
        HeaderValue::from_static(CONTENT_SECURITY_POLICY),
    );
    response
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_asset_is_under_the_viewer_paths_and_the_page_loads_only_embedded_files() {
        for a in ASSETS {
            assert!(is_viewer_path(a.path), "{}", a.path);
        }
        let page = std::str::from_utf8(ASSETS[0].body).unwrap();
        let script = std::str::from_utf8(ASSETS[1].body).unwrap();
        // Every file the page and its script name under /ui/ is embedded.
        for text in [page, script] {
            for (i, _) in text.match_indices("/ui/") {
                let name: String = text[i..]
                    .chars()
                    .take_while(|c| !matches!(c, '"' | '\'' | ')' | ' ' | '`'))
                    .collect();
                assert!(
                    ASSETS.iter().any(|a| a.path == name),
                    "{name} is referenced but not embedded"
                );
            }
        }
        assert!(!page.contains("http://") && !page.contains("https://"));
    }

    /// The committed bundle is the version `ui/package-lock.json` pins, and it exports every
    /// `THREE.` name the viewer uses (`scripts/vendor-ui` rebuilds it from the lock).
    #[test]
    fn the_vendored_three_is_the_locked_version_and_has_what_the_viewer_uses() {
        let ui = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("ui");
        let lock: serde_json::Value =
            serde_json::from_slice(&std::fs::read(ui.join("package-lock.json")).unwrap()).unwrap();
        let version = lock["packages"]["node_modules/three"]["version"]
            .as_str()
            .unwrap();
        let bundle = std::str::from_utf8(ASSETS[3].body).unwrap();
        let banner = bundle.lines().next().unwrap();
        assert!(
            banner.contains(&format!("npm three@{version}")),
            "{banner}: run scripts/vendor-ui"
        );
        let entry = std::fs::read_to_string(ui.join("three-entry.js")).unwrap();
        let script = std::str::from_utf8(ASSETS[1].body).unwrap();
        for (i, _) in script.match_indices("THREE.") {
            let name: String = script[i + 6..]
                .chars()
                .take_while(char::is_ascii_alphanumeric)
                .collect();
            let exported = entry
                .split(|c: char| !c.is_ascii_alphanumeric())
                .any(|w| w == name);
            assert!(
                exported,
                "THREE.{name} is not in ui/three-entry.js: add it, run scripts/vendor-ui"
            );
        }
    }
}
