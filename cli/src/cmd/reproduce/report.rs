//! The report as a list of blocks, written once as Markdown (report.md, figures linked) and
//! once as HTML (report.html, the SVG figures inline), so both always say the same.

use crate::error::CliResult;
use crate::files;
use std::fmt::Write;
use std::path::Path;

pub enum Block {
    Title(String),
    Heading(String),
    Para(String),
    Table {
        head: Vec<String>,
        rows: Vec<Vec<String>>,
    },
    /// Files relative to the report's directory: (svg, png).
    Figure {
        caption: String,
        svg: String,
        png: String,
    },
    Code(String),
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

pub fn markdown(blocks: &[Block]) -> String {
    let mut s = String::new();
    for b in blocks {
        match b {
            Block::Title(t) => {
                let _ = writeln!(s, "# {t}\n");
            }
            Block::Heading(t) => {
                let _ = writeln!(s, "## {t}\n");
            }
            Block::Para(t) => {
                let _ = writeln!(s, "{t}\n");
            }
            Block::Table { head, rows } => {
                // A `|` inside a cell (|ε|, |τ|/P) would end the cell: escape it.
                let cells = |r: &[String]| {
                    r.iter()
                        .map(|c| c.replace('|', "\\|").replace('\n', " "))
                        .collect::<Vec<_>>()
                        .join(" | ")
                };
                let _ = writeln!(s, "| {} |", cells(head));
                let _ = writeln!(
                    s,
                    "|{}|",
                    head.iter().map(|_| "---").collect::<Vec<_>>().join("|")
                );
                for r in rows {
                    let _ = writeln!(s, "| {} |", cells(r));
                }
                s.push('\n');
            }
            Block::Figure { caption, svg, png } => {
                let _ = writeln!(s, "![{caption}]({png})\n\n*{caption}* ([SVG]({svg}))\n");
            }
            Block::Code(t) => {
                let _ = writeln!(s, "```\n{t}\n```\n");
            }
        }
    }
    s
}

pub fn html(blocks: &[Block], dir: &Path) -> String {
    let mut s = String::from(
        "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>grains reproduction</title>\n\
         <style>body{font-family:sans-serif;max-width:1100px;margin:auto;padding:1em}\
         table{border-collapse:collapse;font-size:90%}td,th{border:1px solid #bbb;padding:3px 6px}\
         figure{margin:1.5em 0}figure svg{max-width:100%;height:auto}\
         figcaption{font-style:italic}pre{background:#f4f4f4;padding:.6em;overflow-x:auto}\
         .agrees{background:#d9f2d9}.disagrees{background:#f8d7d7}.undecided{background:#f3ecc8}.calibrated{background:#dde6f5}</style>\n\
         </head><body>\n",
    );
    for b in blocks {
        match b {
            Block::Title(t) => {
                let _ = writeln!(s, "<h1>{}</h1>", escape(t));
            }
            Block::Heading(t) => {
                let _ = writeln!(s, "<h2>{}</h2>", escape(t));
            }
            Block::Para(t) => {
                let _ = writeln!(s, "<p>{}</p>", escape(t));
            }
            Block::Table { head, rows } => {
                s.push_str("<table><tr>");
                for h in head {
                    let _ = write!(s, "<th>{}</th>", escape(h));
                }
                s.push_str("</tr>\n");
                for r in rows {
                    s.push_str("<tr>");
                    for cell in r {
                        let class = match cell.as_str() {
                            "agrees" => " class=\"agrees\"",
                            "disagrees" => " class=\"disagrees\"",
                            "cannot decide" => " class=\"undecided\"",
                            "calibrated" => " class=\"calibrated\"",
                            _ => "",
                        };
                        let _ = write!(s, "<td{class}>{}</td>", escape(cell));
                    }
                    s.push_str("</tr>\n");
                }
                s.push_str("</table>\n");
            }
            Block::Figure { caption, svg, .. } => {
                // Inline the SVG itself (minus its XML declaration) so the page stands alone.
                let inline = std::fs::read_to_string(dir.join(svg)).unwrap_or_default();
                let inline = inline
                    .find("<svg")
                    .map_or(String::new(), |k| inline[k..].to_string());
                let _ = writeln!(
                    s,
                    "<figure>{inline}<figcaption>{}</figcaption></figure>",
                    escape(caption)
                );
            }
            Block::Code(t) => {
                let _ = writeln!(s, "<pre>{}</pre>", escape(t));
            }
        }
    }
    s.push_str("</body></html>\n");
    s
}

pub fn write(blocks: &[Block], dir: &Path) -> CliResult<()> {
    files::write_atomic(&dir.join("report.md"), markdown(blocks).as_bytes())?;
    files::write_atomic(&dir.join("report.html"), html(blocks, dir).as_bytes())
}
