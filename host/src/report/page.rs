//! The page: the header, the metrics, each section's plots, what was not in the folder, and the
//! self-contained HTML around them (inline CSS, and a script that checks the plots rendered).

use super::metrics::metrics_table;
use super::svg::esc;
use super::Section;
use crate::summary::{Metrics, Session};
use std::fmt::Write;
use std::path::Path;

/// The HTML page and the number of plots drawn.
pub(super) fn page(
    dir: &Path,
    session: Option<&Session>,
    metrics: Option<&Metrics>,
    sections: &[Section],
    missing: &[String],
    unreadable: &[String],
) -> (String, usize) {
    let mut plots = 0;
    let mut body = String::new();
    let _ = write!(
        body,
        "<h1>stride report</h1><p class=\"meta\">{}</p>",
        esc(&dir.display().to_string())
    );
    if let Some(s) = session {
        let dev = s.device.as_ref();
        // A hub that never said who it is: its protocol and frame rate as the file had them.
        let or_null = |v: Option<String>| v.unwrap_or_else(|| "null".into());
        let _ = write!(
            body,
            "<p>Recording <code>{}</code>; hub {} firmware {} (protocol v{}), {} Hz frames.</p>",
            esc(&s.recording),
            esc(dev.map_or("unknown", |d| d.board.as_str())),
            esc(dev.map_or("?", |d| d.firmware.as_str())),
            or_null(dev.map(|d| d.protocol.to_string())),
            or_null(dev.map(|d| d.frame_rate_hz.to_string()))
        );
    }
    if let Some(m) = metrics {
        body += &metrics_table(m);
    }
    for Section {
        title,
        plots: ps,
        note,
    } in sections
    {
        let _ = write!(body, "<h2>{}</h2>", esc(title));
        if note.starts_with('<') {
            body += note;
        } else {
            let _ = write!(body, "<p class=\"note\">{}</p>", esc(note));
        }
        body += "<div class=\"plots\">";
        for p in ps {
            match p.svg() {
                Some(svg) => {
                    plots += 1;
                    body += &svg;
                }
                None => {
                    let _ = write!(
                        body,
                        "<p class=\"empty\">{}: no complete cycle or stance to show.</p>",
                        esc(&p.title)
                    );
                }
            }
        }
        body += "</div>";
    }
    body += "<h2>Not in this folder</h2>";
    if missing.is_empty() && unreadable.is_empty() {
        body += "<p>Everything the report looks for was there.</p>";
    } else {
        body += "<ul>";
        for m in missing {
            let _ = write!(body, "<li>{} — not shown</li>", esc(m));
        }
        for u in unreadable {
            let _ = write!(body, "<li class=\"warn\">could not read: {}</li>", esc(u));
        }
        body += "</ul>";
    }
    let html = format!(
        r#"<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>stride report</title>
<meta name="viewport" content="width=device-width, initial-scale=1">
<style>
body{{font-family:system-ui,-apple-system,"Segoe UI",sans-serif;margin:24px auto;max-width:1400px;color:#222;padding:0 16px}}
h1{{font-size:24px}} h2{{font-size:19px;margin-top:32px;border-bottom:1px solid #ccc}}
.plots{{display:flex;flex-wrap:wrap;gap:12px}} svg.plot{{background:#fff;border:1px solid #ddd}}
svg .title{{font-size:14px;font-weight:600}} svg .tick{{font-size:11px;fill:#444}} svg .axis{{font-size:12px}}
svg .legend{{font-size:11px}} svg .grid{{stroke:#eee}} svg .frame{{fill:none;stroke:#888}}
table{{border-collapse:collapse;margin:8px 0}} td,th{{border:1px solid #ccc;padding:3px 8px;text-align:right}}
td:first-child,th:first-child{{text-align:left}} .warn{{color:#b00;font-weight:600}} .note,.meta{{color:#555;font-size:13px}}
</style>
<script>
// Self-check for headless rendering: any script error, console error or empty plot is reported
// in <body data-check>.
(function(){{
  function fail(m){{ if(document.body) document.body.setAttribute('data-check','error: '+m); window.__strideError=m; }}
  window.onerror=function(m){{ fail(String(m)); }};
  var ce=console.error; console.error=function(){{ fail(Array.prototype.join.call(arguments,' ')); ce.apply(console,arguments); }};
  window.addEventListener('load',function(){{
    if(window.__strideError){{ fail(window.__strideError); return; }}
    var empty=[]; var svgs=document.querySelectorAll('svg.plot');
    svgs.forEach(function(s){{ var n=0; s.querySelectorAll('path.series').forEach(function(p){{ if((p.getAttribute('d')||'').split('L').length>2 && p.getTotalLength()>0) n++; }}); if(!n) empty.push(s.id); }});
    document.body.setAttribute('data-check', empty.length ? 'empty plots: '+empty.join(' ') : 'ok '+svgs.length+' plots');
  }});
}})();
</script>
</head><body>
{body}
</body></html>
"#
    );
    (html, plots)
}
