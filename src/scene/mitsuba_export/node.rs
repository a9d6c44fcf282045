//! A small element tree for the XML the exporter writes, serialised by `xmlwriter`
//! (attribute values escaped there), with constructors for Mitsuba 3's parameter tags.
//!
//! Numbers are written with Rust's shortest round-trip formatting, so a value read back
//! as `f32` is the value written, bit for bit.
use glam::Vec3;

/// One XML element: a tag, attributes in order, children, and an optional comment
/// written before it.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Node {
    pub tag: &'static str,
    pub attrs: Vec<(&'static str, String)>,
    pub children: Vec<Node>,
    pub comment: Option<String>,
}

impl Node {
    pub fn new(tag: &'static str) -> Node {
        Node { tag, ..Node::default() }
    }

    /// A plugin element: `<tag type="ty">`.
    pub fn plugin(tag: &'static str, ty: &str) -> Node {
        Node::new(tag).attr("type", ty)
    }

    pub fn attr(mut self, name: &'static str, value: impl Into<String>) -> Node {
        self.attrs.push((name, value.into()));
        self
    }

    pub fn child(mut self, c: Node) -> Node {
        self.children.push(c);
        self
    }

    pub fn children(mut self, c: impl IntoIterator<Item = Node>) -> Node {
        self.children.extend(c);
        self
    }

    pub fn comment(mut self, text: impl Into<String>) -> Node {
        self.comment = Some(text.into());
        self
    }

    /// Serialises the tree as a document with an XML declaration, indented by 4 spaces.
    pub fn to_document(&self) -> String {
        let opt = xmlwriter::Options { indent: xmlwriter::Indent::Spaces(4), ..xmlwriter::Options::default() };
        let mut w = xmlwriter::XmlWriter::new(opt);
        w.write_declaration();
        self.write(&mut w);
        let mut text = w.end_document();
        text.push('\n');
        text
    }

    fn write(&self, w: &mut xmlwriter::XmlWriter) {
        if let Some(c) = &self.comment {
            // `--` may not appear inside an XML comment.
            w.write_comment(&c.replace("--", "- -"));
        }
        w.start_element(self.tag);
        for (k, v) in &self.attrs {
            w.write_attribute(k, v);
        }
        for c in &self.children {
            c.write(w);
        }
        w.end_element();
    }
}

/// A number as written in the file.
pub fn num(x: f32) -> String {
    // `-0` reads back as 0 with the same meaning; keep the file tidy.
    if x == 0.0 { "0".to_string() } else { format!("{x}") }
}

/// `x, y, z`.
pub fn triple(v: Vec3) -> String {
    format!("{}, {}, {}", num(v.x), num(v.y), num(v.z))
}

pub fn float(name: &str, x: f32) -> Node {
    Node::new("float").attr("name", name).attr("value", num(x))
}

pub fn integer(name: &str, x: i64) -> Node {
    Node::new("integer").attr("name", name).attr("value", x.to_string())
}

pub fn boolean(name: &str, x: bool) -> Node {
    Node::new("boolean").attr("name", name).attr("value", x.to_string())
}

pub fn string(name: &str, s: &str) -> Node {
    Node::new("string").attr("name", name).attr("value", s)
}

pub fn rgb(name: &str, c: Vec3) -> Node {
    Node::new("rgb").attr("name", name).attr("value", triple(c))
}

pub fn point(name: &str, p: Vec3) -> Node {
    Node::new("point").attr("name", name).attr("x", num(p.x)).attr("y", num(p.y)).attr("z", num(p.z))
}

pub fn vector(name: &str, p: Vec3) -> Node {
    Node::new("vector").attr("name", name).attr("x", num(p.x)).attr("y", num(p.y)).attr("z", num(p.z))
}

/// `<transform name><lookat origin target up/></transform>`.
pub fn look_at(name: &str, origin: Vec3, target: Vec3, up: Vec3) -> Node {
    Node::new("transform").attr("name", name).child(Node::new("lookat").attr("origin", triple(origin)).attr("target", triple(target)).attr("up", triple(up)))
}

/// `<transform name><matrix value="..."/></transform>` of a 3 × 3 matrix, row by row.
pub fn matrix3(name: &str, m: glam::Mat3) -> Node {
    let rows = [m.row(0), m.row(1), m.row(2)];
    let value = rows.iter().map(|r| triple(*r)).collect::<Vec<_>>().join(", ");
    Node::new("transform").attr("name", name).child(Node::new("matrix").attr("value", value))
}
