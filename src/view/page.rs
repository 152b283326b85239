//! The page's bytes: `viewer.html` with `viewer.js` and the scene's JSON put in, and a batch's
//! index page. Nothing in either loads from outside the file: the Content-Security-Policy in
//! `viewer.html` refuses every request but `data:` pictures, so that a page mailed or put on a
//! share shows the same thing offline.

use super::scene::Scene;
use crate::error::{Error, Result};

const TEMPLATE: &str = include_str!("viewer.html");
const SCRIPT: &str = include_str!("viewer.js");
const SCRIPT_AT: &str = "/*{{SCRIPT}}*/";
const DATA_AT: &str = "{{DATA}}";

/// The viewer of `scene`.
pub(super) fn html(scene: &Scene) -> Result<Vec<u8>> {
    let json = serde_json::to_string(scene).map_err(|e| Error::Usage(format!("the viewer's data: {e}")))?;
    // `<` only occurs in JSON's strings, where `\u003c` is the same character: no `</script>` in
    // a name can end the data's element early.
    let json = json.replace('<', "\\u003c");
    // The template is cut before anything is put in, so that nothing in the data is taken for a place.
    let (head, rest) = TEMPLATE.split_once(DATA_AT).expect("viewer.html has the data's place");
    let (middle, tail) = rest.split_once(SCRIPT_AT).expect("viewer.html has the script's place, after the data's");
    let mut out = String::with_capacity(TEMPLATE.len() + SCRIPT.len() + json.len());
    for part in [head, &json, middle, SCRIPT, tail] {
        out.push_str(part);
    }
    Ok(out.into_bytes())
}

/// One take of a batch's index page.
#[derive(Debug, Clone)]
pub struct IndexRow {
    pub take: String,
    /// Its viewer, relative to the index page; `None` where it has none (it failed).
    pub view: Option<String>,
    pub status: String,
    pub frames: usize,
    pub verdict: Option<String>,
    pub iou: Option<f64>,
    pub seconds_per_frame: f64,
    pub error: Option<String>,
}

/// Text as HTML shows it literally.
fn escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;").replace('\'', "&#39;")
}

/// A link's target, each path segment percent-encoded but for the characters a file name may
/// safely keep (a take's name is a plain file name: `camera::check_name`'s rule).
fn href(path: &str) -> String {
    path.split('/')
        .map(|seg| {
            seg.bytes()
                .map(|b| match b {
                    b'A'..=b'Z' | b'a'..=b'z' | b'0'..=b'9' | b'-' | b'_' | b'.' => (b as char).to_string(),
                    _ => format!("%{b:02X}"),
                })
                .collect::<String>()
        })
        .collect::<Vec<_>>()
        .join("/")
}

/// A batch's index page: one row per take with its verdict and figures, linking its viewer.
pub fn index_page(title: &str, rows: &[IndexRow]) -> Vec<u8> {
    let mut body = String::new();
    for r in rows {
        let name = match &r.view {
            Some(v) => format!("<a href=\"{}\">{}</a>", escape(&href(v)), escape(&r.take)),
            None => escape(&r.take),
        };
        let verdict = r.verdict.as_deref().unwrap_or("-");
        let iou = r.iou.map_or("-".to_string(), |x| format!("{x:.2}"));
        let error = r.error.as_deref().map_or(String::new(), |e| format!("<div class=\"error\">{}</div>", escape(e)));
        body += &format!(
            "<tr class=\"{v}\"><td>{name}{error}</td><td>{}</td><td>{}</td><td class=\"verdict\">{v}</td><td>{iou}</td><td>{:.3}</td></tr>\n",
            escape(&r.status),
            r.frames,
            r.seconds_per_frame,
            v = escape(verdict),
        );
    }
    let title = escape(title);
    format!(
        "<!doctype html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n\
         <meta http-equiv=\"Content-Security-Policy\" content=\"default-src 'none'; style-src 'unsafe-inline'\">\n\
         <title>{title}</title>\n<style>\n{INDEX_STYLE}</style></head>\n<body><h1>{title}</h1>\n\
         <p>{n} takes; each name opens its viewer. The verdict is the view check's: good where every camera's model IoU is {good} or more, \
         failed under {failed} on average.</p>\n\
         <table><thead><tr><th>take</th><th>status</th><th>frames</th><th>verdict</th><th>model IoU</th><th>s/frame</th></tr></thead>\n\
         <tbody>\n{body}</tbody></table>\n<p class=\"small\">vk-posetrack {commit}</p></body></html>\n",
        n = rows.len(),
        good = crate::record::Verdict::GOOD_IOU,
        failed = crate::record::Verdict::FAILED_IOU,
        commit = escape(crate::COMMIT),
    )
    .into_bytes()
}

const INDEX_STYLE: &str = "body { font: 14px system-ui, sans-serif; margin: 2em; color: #222; }
table { border-collapse: collapse; }
td, th { padding: 4px 12px; border-bottom: 1px solid #ddd; text-align: left; }
tr.good .verdict { color: #1a7f37; } tr.poor .verdict { color: #b35900; } tr.failed .verdict { color: #c62828; font-weight: bold; }
.error { color: #c62828; font-size: 12px; } .small { color: #777; font-size: 12px; }
";

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_index_escapes_what_it_is_given() {
        let row = IndexRow {
            take: "a<b>&\"c".into(),
            view: Some("a b/view.html".into()),
            status: "tracked".into(),
            frames: 3,
            verdict: Some("good".into()),
            iou: Some(0.81),
            seconds_per_frame: 0.5,
            error: Some("<script>".into()),
        };
        let page = String::from_utf8(index_page("runs", &[row])).unwrap();
        assert!(page.contains("a&lt;b&gt;&amp;&quot;c") && page.contains("&lt;script&gt;"), "{page}");
        assert!(page.contains("href=\"a%20b/view.html\"") && page.contains("0.81"));
        assert!(!page.contains("<script"), "the index runs no script");
    }
}
