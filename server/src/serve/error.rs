//! Errors the API answers with: a status and a JSON body that says what was
//! wrong and, where one field is to blame, which.

use axum::Json;
use axum::extract::rejection::BytesRejection;
use axum::extract::{FromRequest, Request};
use axum::http::StatusCode;
use axum::response::{IntoResponse, Response};
use serde::Serialize;
use serde::de::DeserializeOwned;
use utoipa::ToSchema;

/// The body of every 4xx and 5xx answer.
#[derive(Debug, Serialize, ToSchema)]
pub struct ErrorBody {
    /// What went wrong, in a sentence.
    pub error: String,
    /// The offending field of the request (`overrides.modes.p1`, `goals[2]`), if one is to blame.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub field: Option<String>,
}

#[derive(Debug)]
pub struct ApiError {
    pub status: StatusCode,
    pub body: ErrorBody,
}

impl ApiError {
    pub fn new(status: StatusCode, error: impl Into<String>) -> Self {
        Self { status, body: ErrorBody { error: error.into(), field: None } }
    }

    pub fn field(status: StatusCode, field: impl Into<String>, error: impl Into<String>) -> Self {
        Self { status, body: ErrorBody { error: error.into(), field: Some(field.into()) } }
    }

    pub fn invalid(field: impl Into<String>, error: impl Into<String>) -> Self {
        Self::field(StatusCode::UNPROCESSABLE_ENTITY, field, error)
    }

    pub fn not_found(what: impl Into<String>) -> Self {
        Self::new(StatusCode::NOT_FOUND, what)
    }

    pub fn conflict(error: impl Into<String>) -> Self {
        Self::new(StatusCode::CONFLICT, error)
    }

    pub fn internal(error: impl std::fmt::Display) -> Self {
        Self::new(StatusCode::INTERNAL_SERVER_ERROR, format!("{error:#}"))
    }
}

impl IntoResponse for ApiError {
    fn into_response(self) -> Response {
        (self.status, Json(self.body)).into_response()
    }
}

/// A config value that cannot be run: a 422 naming its field.
impl From<babble_engine::config::ConfigError> for ApiError {
    fn from(e: babble_engine::config::ConfigError) -> Self {
        ApiError::invalid(e.field, e.message)
    }
}

impl From<anyhow::Error> for ApiError {
    fn from(e: anyhow::Error) -> Self {
        ApiError::internal(e)
    }
}

/// A JSON request body whose errors name the field: `Json` says only "failed
/// to deserialize", which does not tell a user which of twenty fields it was.
/// Malformed JSON is a 400, a well-formed body of the wrong shape a 422, a
/// body over the limit a 413.
pub struct Body<T>(pub T);

impl<S: Send + Sync, T: DeserializeOwned> FromRequest<S> for Body<T> {
    type Rejection = ApiError;

    async fn from_request(req: Request, state: &S) -> Result<Self, ApiError> {
        let bytes = axum::body::Bytes::from_request(req, state).await.map_err(|e: BytesRejection| {
            if e.status() == StatusCode::PAYLOAD_TOO_LARGE {
                ApiError::new(StatusCode::PAYLOAD_TOO_LARGE, format!("request body too large: {e}"))
            } else {
                ApiError::new(e.status(), e.body_text())
            }
        })?;
        parse(&bytes).map(Body)
    }
}

/// Parses a JSON body as [`Body`] does.
pub fn parse<T: DeserializeOwned>(bytes: &[u8]) -> Result<T, ApiError> {
    let mut de = serde_json::Deserializer::from_slice(bytes);
    let value: T = serde_path_to_error::deserialize(&mut de).map_err(|e| {
        let path = e.path().to_string();
        classify(Some(path), e.into_inner())
    })?;
    de.end().map_err(|e| classify(None, e))?;
    Ok(value)
}

fn classify(path: Option<String>, e: serde_json::Error) -> ApiError {
    match (e.classify(), path) {
        (serde_json::error::Category::Data, Some(path)) => ApiError::invalid(path, e.to_string()),
        _ => ApiError::new(StatusCode::BAD_REQUEST, format!("malformed JSON: {e}")),
    }
}
