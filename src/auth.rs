//! API-key access control. With keys configured, protected routes require
//! `Authorization: Bearer KEY`; each key is an owner, and maps are scoped to
//! their owner. Without keys the service is open and every caller is the one
//! anonymous owner `""`.
//!
//! Keys are kept only as SHA-256 digests; the owner id stored with a map is a
//! (differently salted) digest, so the database never holds a usable key.

use crate::error::ApiError;
use crate::state::AppState;
use axum::extract::{FromRequestParts, Request, State};
use axum::http::header;
use axum::http::request::Parts;
use axum::middleware::Next;
use axum::response::Response;
use sha2::{Digest, Sha256};
use std::collections::HashMap;

/// Who is calling: the owner id maps are stored under.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct Owner(pub String);

impl Owner {
    /// The single owner of an open (keyless) service.
    pub fn anonymous() -> Owner {
        Owner(String::new())
    }
    pub fn as_str(&self) -> &str {
        &self.0
    }
}

impl<S: Send + Sync> FromRequestParts<S> for Owner {
    type Rejection = ApiError;

    /// The owner the [`require_key`] middleware put in the request.
    async fn from_request_parts(parts: &mut Parts, _: &S) -> Result<Self, Self::Rejection> {
        parts.extensions.get::<Owner>().cloned().ok_or_else(|| {
            ApiError::Internal("route is not behind the access-control middleware".into())
        })
    }
}

/// The configured keys (empty: open service).
#[derive(Debug, Clone, Default)]
pub struct ApiKeys {
    /// SHA-256 of the key → owner id.
    owners: HashMap<[u8; 32], Owner>,
}

fn key_digest(key: &str) -> [u8; 32] {
    Sha256::digest(key.as_bytes()).into()
}

/// The owner id of `key`: 32 hex digits of SHA-256("skyplan owner\0" ‖ key).
pub fn owner_of_key(key: &str) -> Owner {
    let mut h = Sha256::new();
    h.update(b"skyplan owner\0");
    h.update(key.as_bytes());
    Owner(hex::encode(&h.finalize()[..16]))
}

impl ApiKeys {
    pub fn new<I: IntoIterator<Item = String>>(keys: I) -> Self {
        ApiKeys {
            owners: keys
                .into_iter()
                .map(|k| (key_digest(&k), owner_of_key(&k)))
                .collect(),
        }
    }
    /// Whether the service is open (no keys configured).
    pub fn is_open(&self) -> bool {
        self.owners.is_empty()
    }
    pub fn len(&self) -> usize {
        self.owners.len()
    }
    pub fn is_empty(&self) -> bool {
        self.owners.is_empty()
    }

    /// The caller's owner, from the `Authorization` header value.
    pub fn authenticate(&self, authorization: Option<&str>) -> Result<Owner, ApiError> {
        if self.is_open() {
            return Ok(Owner::anonymous());
        }
        let value = authorization.ok_or(ApiError::Unauthorized(
            "this route requires `Authorization: Bearer KEY`",
        ))?;
        let (scheme, key) = value.trim().split_once(' ').ok_or(ApiError::Unauthorized(
            "expected `Authorization: Bearer KEY`",
        ))?;
        if !scheme.eq_ignore_ascii_case("bearer") {
            return Err(ApiError::Unauthorized("expected the Bearer scheme"));
        }
        self.owners
            .get(&key_digest(key.trim()))
            .cloned()
            .ok_or(ApiError::Unauthorized("unknown API key"))
    }
}

/// Middleware on protected routes: authenticates and puts the [`Owner`] in
/// the request extensions.
pub async fn require_key(
    State(state): State<AppState>,
    mut req: Request,
    next: Next,
) -> Result<Response, ApiError> {
    let auth = req
        .headers()
        .get(header::AUTHORIZATION)
        .and_then(|v| v.to_str().ok());
    let owner = state.keys.authenticate(auth)?;
    req.extensions_mut().insert(owner);
    Ok(next.run(req).await)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn open_service_makes_everyone_anonymous() {
        let keys = ApiKeys::new(Vec::<String>::new());
        assert_eq!(keys.authenticate(None).unwrap(), Owner::anonymous());
    }

    #[test]
    fn distinct_keys_are_distinct_owners() {
        let keys = ApiKeys::new(["alpha".to_string(), "beta".to_string()]);
        let a = keys.authenticate(Some("Bearer alpha")).unwrap();
        let b = keys.authenticate(Some("bearer beta")).unwrap();
        assert_ne!(a, b);
        assert_eq!(a, owner_of_key("alpha"));
        assert_ne!(
            a.0,
            hex::encode(key_digest("alpha"))[..32],
            "owner id is not the key digest"
        );
    }

    #[test]
    fn rejects_missing_unknown_and_non_bearer_credentials() {
        let keys = ApiKeys::new(["alpha".to_string()]);
        for h in [
            None,
            Some("alpha"),
            Some("Basic alpha"),
            Some("Bearer nope"),
        ] {
            let e = keys.authenticate(h).unwrap_err();
            assert_eq!(e.status(), axum::http::StatusCode::UNAUTHORIZED, "{h:?}");
        }
    }
}
