//! Markup shared by every output: [`Table`] (a table of preformatted
//! cells that renders to CSV, aligned text and HTML) and HTML [`escape`].
//! The report's tables, its validation and its page build on this module
//! and never on each other's markup.

/// Escapes text for HTML element content and attribute values.
pub fn escape(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            '\'' => o.push_str("&#39;"),
            c => o.push(c),
        }
    }
    o
}

/// A table of preformatted cells.
#[derive(Clone, Debug, PartialEq)]
pub struct Table {
    /// Caption.
    pub title: String,
    /// Column headers.
    pub columns: Vec<String>,
    /// Rows, each as long as `columns`.
    pub rows: Vec<Vec<String>>,
}

impl Table {
    /// An empty table with these columns.
    pub fn new(title: impl Into<String>, columns: &[&str]) -> Table {
        Table {
            title: title.into(),
            columns: columns.iter().map(|c| c.to_string()).collect(),
            rows: Vec::new(),
        }
    }

    /// RFC 4180 CSV (fields with commas or quotes are quoted).
    pub fn to_csv(&self) -> String {
        let field = |f: &String| roost_io::csv_cell(f);
        let mut s = String::new();
        for row in std::iter::once(&self.columns).chain(&self.rows) {
            s.push_str(&row.iter().map(field).collect::<Vec<_>>().join(","));
            s.push('\n');
        }
        s
    }

    /// Aligned plain text with the title on top: readable in a diff.
    pub fn to_text(&self) -> String {
        let mut w: Vec<usize> = self.columns.iter().map(|c| c.chars().count()).collect();
        for row in &self.rows {
            for (i, c) in row.iter().enumerate() {
                w[i] = w[i].max(c.chars().count());
            }
        }
        let line = |row: &[String]| {
            let cells: Vec<String> = row
                .iter()
                .enumerate()
                .map(|(i, c)| format!("{c:>width$}", width = w[i]))
                .collect();
            cells.join("  ").trim_end().to_string() + "\n"
        };
        let mut s = format!("{}\n", self.title);
        s.push_str(&line(&self.columns));
        for row in &self.rows {
            s.push_str(&line(row));
        }
        s
    }

    /// An HTML `<table>` with its caption; cells are escaped.
    pub fn to_html(&self) -> String {
        let mut s = format!(
            "<table>\n<caption>{}</caption>\n<thead><tr>",
            escape(&self.title)
        );
        for c in &self.columns {
            s.push_str(&format!("<th>{}</th>", escape(c)));
        }
        s.push_str("</tr></thead>\n<tbody>\n");
        for row in &self.rows {
            s.push_str("<tr>");
            for c in row {
                s.push_str(&format!("<td>{}</td>", escape(c)));
            }
            s.push_str("</tr>\n");
        }
        s.push_str("</tbody>\n</table>\n");
        s
    }
}
