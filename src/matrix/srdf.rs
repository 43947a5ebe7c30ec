//! MoveIt's SRDF for a collision matrix: one `<disable_collisions link1 link2 reason/>` per
//! `Adjacent`, `Never` or `Always` pair of robot links (scene bodies are not URDF links, so
//! their rows stay in the table and the JSON only).

use std::fmt::Write;

use super::Matrix;

/// XML attribute text: `&`, `<`, `>`, `"` and `'` escaped.
pub fn xml_escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            c => out.push(c),
        }
    }
    out
}

/// The SRDF document.
pub fn srdf(m: &Matrix) -> String {
    let u = &m.fr.urdf;
    let mut s = String::new();
    let _ = writeln!(s, "<?xml version=\"1.0\"?>");
    let _ = writeln!(
        s,
        "<!-- confmap collision-matrix: Never and Always proven over every joint's whole range \
         (step {} deg, safe distance {} mm) -->",
        m.step, m.fr.scene.safe_distance
    );
    let _ = writeln!(s, "<robot name=\"{}\">", xml_escape(&m.fr.urdf_name));
    for e in &m.entries {
        let (Some(la), Some(lb)) = (m.fr.link_of[e.a], m.fr.link_of[e.b]) else {
            continue;
        };
        if e.class.disables() {
            let _ = writeln!(
                s,
                "  <disable_collisions link1=\"{}\" link2=\"{}\" reason=\"{}\"/>",
                xml_escape(&u.links[la].name),
                xml_escape(&u.links[lb].name),
                e.class.name()
            );
        }
    }
    s.push_str("</robot>\n");
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn escapes_every_markup_character() {
        assert_eq!(
            xml_escape("a&b<c>d\"e'f"),
            "a&amp;b&lt;c&gt;d&quot;e&apos;f"
        );
        assert_eq!(xml_escape("link_1"), "link_1");
    }
}
