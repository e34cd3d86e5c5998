//! The page: the header, the metrics, each section's plots, what was not in the folder, and the
//! self-contained HTML around them (inline CSS, a script that checks the plots rendered, and a
//! Content-Security-Policy that lets no other script run), built with maud, which escapes every
//! value it inserts.

use super::metrics::metrics_table;
use super::Section;
use crate::summary::{Metrics, Session};
use base64::Engine;
use maud::{html, Markup, PreEscaped, DOCTYPE};
use sha2::{Digest, Sha256};
use std::path::Path;

/// The page's style sheet.
const STYLE: &str = r#"
body{font-family:system-ui,-apple-system,"Segoe UI",sans-serif;margin:24px auto;max-width:1400px;color:#222;padding:0 16px}
h1{font-size:24px} h2{font-size:19px;margin-top:32px;border-bottom:1px solid #ccc}
.plots{display:flex;flex-wrap:wrap;gap:12px} svg.plot{background:#fff;border:1px solid #ddd}
svg .title{font-size:14px;font-weight:600} svg .tick{font-size:11px;fill:#444} svg .axis{font-size:12px}
svg .legend{font-size:11px} svg .grid{stroke:#eee} svg .frame{fill:none;stroke:#888}
table{border-collapse:collapse;margin:8px 0} td,th{border:1px solid #ccc;padding:3px 8px;text-align:right}
td:first-child,th:first-child{text-align:left} .warn{color:#b00;font-weight:600} .note,.meta{color:#555;font-size:13px}
"#;

/// The page's one script: a self-check for headless rendering — any script error, console
/// error or empty plot is reported in `<body data-check>`. The Content-Security-Policy allows
/// this script (by its hash) and no other.
const SELF_CHECK: &str = r#"
(function(){
  function fail(m){ if(document.body) document.body.setAttribute('data-check','error: '+m); window.__strideError=m; }
  window.onerror=function(m){ fail(String(m)); };
  var ce=console.error; console.error=function(){ fail(Array.prototype.join.call(arguments,' ')); ce.apply(console,arguments); };
  window.addEventListener('load',function(){
    if(window.__strideError){ fail(window.__strideError); return; }
    var empty=[]; var svgs=document.querySelectorAll('svg.plot');
    svgs.forEach(function(s){ var n=0; s.querySelectorAll('path.series').forEach(function(p){ if((p.getAttribute('d')||'').split('L').length>2 && p.getTotalLength()>0) n++; }); if(!n) empty.push(s.id); });
    document.body.setAttribute('data-check', empty.length ? 'empty plots: '+empty.join(' ') : 'ok '+svgs.length+' plots');
  });
})();
"#;

/// The Content-Security-Policy: nothing fetched, inline styles, and only the self-check script
/// (by its SHA-256) — a script that data smuggled into the page would not run.
pub(super) fn content_security_policy() -> String {
    let hash = base64::engine::general_purpose::STANDARD.encode(Sha256::digest(SELF_CHECK));
    format!(
        "default-src 'none'; style-src 'unsafe-inline'; script-src 'sha256-{hash}'; \
         base-uri 'none'; form-action 'none'"
    )
}

/// The HTML page and the number of plots drawn. Every value from the folder goes in through
/// maud, escaped.
pub(super) fn page(
    dir: &Path,
    session: Option<&Session>,
    metrics: Option<&Metrics>,
    sections: &[Section],
    missing: &[String],
    unreadable: &[String],
) -> (String, usize) {
    let drawn: Vec<Vec<Result<Markup, &str>>> = sections
        .iter()
        .map(|s| {
            s.plots
                .iter()
                .map(|p| p.svg().ok_or(p.title.as_str()))
                .collect()
        })
        .collect();
    let plots = drawn.iter().flatten().filter(|p| p.is_ok()).count();
    let dev = session.and_then(|s| s.device.as_ref());
    let page = html! {
        (DOCTYPE)
        html lang="en" {
            head {
                meta charset="utf-8";
                meta http-equiv="Content-Security-Policy" content=(content_security_policy());
                title { "stride report" }
                meta name="viewport" content="width=device-width, initial-scale=1";
                style { (PreEscaped(STYLE)) }
                script { (PreEscaped(SELF_CHECK)) }
            }
            body {
                h1 { "stride report" }
                p.meta { (dir.display().to_string()) }
                @if let Some(s) = session {
                    // A hub that never said who it is: its protocol and frame rate as unknown.
                    p {
                        "Recording " code { (s.recording) } "; hub "
                        (dev.map_or("unknown", |d| d.board.as_str())) " firmware "
                        (dev.map_or("?", |d| d.firmware.as_str())) " (protocol v"
                        (dev.map_or("null".to_string(), |d| d.protocol.to_string())) "), "
                        (dev.map_or("null".to_string(), |d| d.frame_rate_hz.to_string()))
                        " Hz frames."
                    }
                }
                @if let Some(m) = metrics {
                    (metrics_table(m))
                }
                @for (section, svgs) in sections.iter().zip(&drawn) {
                    h2 { (section.title) }
                    (section.note)
                    div.plots {
                        @for svg in svgs {
                            @match svg {
                                Ok(svg) => (svg),
                                Err(title) => p.empty { (title) ": no complete cycle or stance to show." },
                            }
                        }
                    }
                }
                h2 { "Not in this folder" }
                @if missing.is_empty() && unreadable.is_empty() {
                    p { "Everything the report looks for was there." }
                } @else {
                    ul {
                        @for m in missing { li { (m) " — not shown" } }
                        @for u in unreadable { li.warn { "could not read: " (u) } }
                    }
                }
            }
        }
    };
    (page.into_string() + "\n", plots)
}
