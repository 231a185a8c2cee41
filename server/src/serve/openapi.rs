//! The OpenAPI document of the API, generated from the handlers' annotations
//! so that it cannot drift from the code.

use axum::Json;
use utoipa::OpenApi;

use super::{api, error, experiment, live, state, stream};

#[derive(OpenApi)]
#[openapi(
    info(
        title = "babble",
        description = "Curiosity-driven learners (SAGG-RIAC and its baselines) hosted live: create \
experiments from presets, watch them over a WebSocket, pause, step, retune p1/p2/p3 and the region \
tree, and give them social-guidance goals, islands of exploration and demonstrations. Every change is logged with the round it landed at, so \
config + seed + log replay a run exactly. With a token set (`babble serve --bind …`), every request \
but GET needs `Authorization: Bearer TOKEN`."
    ),
    paths(
        api::health,
        api::presets,
        document,
        api::create,
        api::list,
        api::get,
        api::delete,
        api::pause,
        api::resume,
        api::stop,
        api::continue_run,
        api::step,
        api::speed,
        api::params,
        api::goals,
        api::remove_island,
        api::demonstrations,
        api::events,
        api::gait,
        api::files,
        api::archive,
        api::file,
        stream::stream,
    ),
    components(schemas(
        error::ErrorBody,
        state::CreateRequest,
        api::Created,
        api::Health,
        api::Preset,
        api::ExperimentInfo,
        api::ExperimentDetail,
        api::StepRequest,
        api::ContinueRequest,
        api::SpeedRequest,
        api::ParamsPatch,
        api::ParamsChanged,
        api::GoalsRequest,
        api::GoalsAccepted,
        api::DemonstrationsRequest,
        api::DemonstrationsAccepted,
        experiment::Landed,
        live::Progress,
        live::Status,
    ))
)]
pub struct ApiDoc;

/// This document.
#[utoipa::path(get, path = "/api/openapi.json", responses((status = 200, description = "OpenAPI 3.1 document")))]
pub async fn document() -> Json<utoipa::openapi::OpenApi> {
    Json(ApiDoc::openapi())
}
