//! The dashboard's files (`web/`), built into the binary so that `babble
//! serve` needs nothing beside it: the page, its ES modules, and the one
//! browser library it uses (uPlot, for the curves; `web/vendor/`).

use axum::Router;
use axum::http::header;
use axum::response::IntoResponse;
use axum::routing::get;

use super::state::AppState;

const HTML: &str = "text/html; charset=utf-8";
const JS: &str = "text/javascript; charset=utf-8";
const CSS: &str = "text/css; charset=utf-8";

/// Path, content type and content of every file the page loads.
const FILES: [(&str, &str, &str); 16] = [
    ("/", HTML, include_str!("../../../web/index.html")),
    ("/app.js", JS, include_str!("../../../web/app.js")),
    ("/page.js", JS, include_str!("../../../web/page.js")),
    ("/controls.js", JS, include_str!("../../../web/controls.js")),
    ("/space.js", JS, include_str!("../../../web/space.js")),
    ("/body.js", JS, include_str!("../../../web/body.js")),
    ("/curves.js", JS, include_str!("../../../web/curves.js")),
    ("/api.js", JS, include_str!("../../../web/api.js")),
    ("/state.js", JS, include_str!("../../../web/state.js")),
    ("/plane.js", JS, include_str!("../../../web/plane.js")),
    ("/series.js", JS, include_str!("../../../web/series.js")),
    ("/chart.js", JS, include_str!("../../../web/chart.js")),
    ("/style.css", CSS, include_str!("../../../web/style.css")),
    ("/vendor/uplot/uPlot.iife.min.js", JS, include_str!("../../../web/vendor/uplot/uPlot.iife.min.js")),
    ("/vendor/uplot/uPlot.min.css", CSS, include_str!("../../../web/vendor/uplot/uPlot.min.css")),
    // Browsers ask for it whatever the page's own icon says.
    ("/favicon.ico", "image/svg+xml", include_str!("../../../web/favicon.svg")),
];

pub fn routes() -> Router<AppState> {
    FILES.iter().fold(Router::new(), |router, &(path, kind, body)| {
        router.route(path, get(move || async move { ([(header::CONTENT_TYPE, kind)], body).into_response() }))
    })
}
