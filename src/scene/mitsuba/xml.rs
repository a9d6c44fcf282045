//! Reading a Mitsuba 3 scene's XML (with `roxmltree`) into an owned element tree, with
//! `<include>` files spliced in and `$name` parameters substituted, every element and
//! attribute keeping its file:line:col.
//!
//! Parameters, as Mitsuba 3's parser resolves them: a `-D name=value` from the command
//! line wins; otherwise the first `<default name="..." value="..."/>` seen in document
//! order gives the value. `$name` (letters, digits, `_`) is replaced in every attribute of
//! every element after that point; a `$name` with no value is an error at its attribute.
//! An `<include filename="..."/>` (relative to the file it is written in) is replaced by
//! the children of the included file's `<scene>`; an include cycle is an error at the
//! `<include>` that closes it.
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::Result;

use super::error::Loc;

/// An attribute's value after substitution, and where it was written.
#[derive(Clone, Debug)]
pub struct Attr {
    pub name: String,
    pub value: String,
    pub loc: Loc,
}

/// An element of the expanded scene tree.
#[derive(Clone, Debug)]
pub struct Element {
    pub tag: String,
    pub attrs: Vec<Attr>,
    pub children: Vec<Element>,
    pub loc: Loc,
}

impl Element {
    /// The attribute `name`, if present.
    pub fn attr(&self, name: &str) -> Option<&Attr> {
        self.attrs.iter().find(|a| a.name == name)
    }

    /// The attribute `name`, or an error at the element saying it is missing.
    pub fn required(&self, name: &str) -> Result<&Attr> {
        self.attr(name).ok_or_else(|| self.loc.error(format!("<{}> needs a `{name}` attribute", self.tag)))
    }

    /// Refuses attributes other than `allowed`.
    pub fn only_attrs(&self, allowed: &[&str]) -> Result<()> {
        match self.attrs.iter().find(|a| !allowed.contains(&a.name.as_str())) {
            Some(a) => Err(a.loc.error(format!("<{}> has no attribute `{}` (it takes: {})", self.tag, a.name, allowed.join(", ")))),
            None => Ok(()),
        }
    }
}

/// Deepest `<include>` nesting accepted (a cycle is caught before; this bounds a chain).
const MAX_INCLUDE_DEPTH: usize = 32;

/// Reads the scene file at `path` with its includes, substituting parameters; returns the
/// `<scene>` element. `defines` are the command line's `-D name=value`.
pub fn load(path: &Path, defines: &[(String, String)]) -> Result<Element> {
    let text = crate::scene::load::read_scene_text(path)?;
    load_text(path, text, defines)
}

/// [`load`] of the scene file's text already read (its includes are read from disk,
/// relative to `path`).
pub fn load_text(path: &Path, text: String, defines: &[(String, String)]) -> Result<Element> {
    let mut params: HashMap<String, String> = defines.iter().cloned().collect();
    let mut stack = vec![canonical(path)];
    parse_scene_text(path, text, &mut params, &mut stack)
}

fn canonical(path: &Path) -> PathBuf {
    std::fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf())
}

/// Parses one file (the main scene or an include) into its `<scene>` element.
fn read_scene_file(path: &Path, params: &mut HashMap<String, String>, stack: &mut Vec<PathBuf>) -> Result<Element> {
    let text = crate::scene::load::read_scene_text(path)?;
    parse_scene_text(path, text, params, stack)
}

fn parse_scene_text(path: &Path, text: String, params: &mut HashMap<String, String>, stack: &mut Vec<PathBuf>) -> Result<Element> {
    let file = Arc::new(path.to_path_buf());
    let opts = roxmltree::ParsingOptions { allow_dtd: true, ..roxmltree::ParsingOptions::default() };
    let doc = roxmltree::Document::parse_with_options(&text, opts).map_err(|e| {
        let p = e.pos();
        Loc { file: file.clone(), line: p.row as usize, col: p.col as usize }.error(format!("malformed XML: {e}"))
    })?;
    let loc_at = |pos: usize| {
        let p = doc.text_pos_at(pos);
        Loc { file: file.clone(), line: p.row as usize, col: p.col as usize }
    };
    let root = doc.root_element();
    let root_loc = loc_at(root.range().start);
    if root.tag_name().name() != "scene" {
        return Err(root_loc.error(format!("the root element is <{}>: a Mitsuba scene file starts with <scene version=\"3.0.0\">", root.tag_name().name())));
    }
    let mut reader = Reader { params, stack, loc_at: &loc_at };
    let scene = reader.element(root)?;
    check_version(&scene)?;
    Ok(scene)
}

/// Mitsuba 3 reads version 2 and 3 files as they are (older ones through its upgrade
/// rules, which rename many parameters; photonlab does not apply them).
fn check_version(scene: &Element) -> Result<()> {
    let v = scene.required("version")?;
    let major = v.value.split('.').next().and_then(|m| m.trim().parse::<u32>().ok());
    match major {
        Some(2 | 3) => Ok(()),
        Some(m) if m < 2 => Err(v.loc.error(format!(
            "scene version {}: files older than 2.0 use the Mitsuba 0.x names (toWorld, intIOR, ...); load and save it with Mitsuba 3 first, or write version=\"3.0.0\" names",
            v.value
        ))),
        _ => Err(v.loc.error(format!("scene version `{}`: expected a version such as 3.0.0 (photonlab reads versions 2 and 3)", v.value))),
    }
}

struct Reader<'a> {
    params: &'a mut HashMap<String, String>,
    stack: &'a mut Vec<PathBuf>,
    loc_at: &'a dyn Fn(usize) -> Loc,
}

impl Reader<'_> {
    /// Converts an element, substituting its attributes and expanding `<default>` and
    /// `<include>` among its children in document order.
    fn element(&mut self, node: roxmltree::Node) -> Result<Element> {
        let loc = (self.loc_at)(node.range().start);
        let mut attrs = Vec::new();
        for a in node.attributes() {
            let aloc = (self.loc_at)(a.range_value().start);
            let value = substitute(a.value(), self.params).map_err(|name| {
                aloc.error(format!("`${name}` has no value: give one with `-D {name}=VALUE` or declare <default name=\"{name}\" value=\"...\"/>"))
            })?;
            attrs.push(Attr { name: a.name().to_string(), value, loc: aloc });
        }
        let mut el = Element { tag: node.tag_name().name().to_string(), attrs, children: Vec::new(), loc };
        for child in node.children() {
            if child.is_text() {
                if let Some(t) = child.text().filter(|t| !t.trim().is_empty()) {
                    let tloc = (self.loc_at)(child.range().start + (t.len() - t.trim_start().len()));
                    return Err(tloc.error(format!("unexpected text `{}` inside <{}> (Mitsuba values go in attributes)", t.trim(), el.tag)));
                }
                continue;
            }
            if !child.is_element() {
                continue;
            }
            match child.tag_name().name() {
                "default" => {
                    let d = self.element(child)?;
                    d.only_attrs(&["name", "value"])?;
                    let (name, value) = (d.required("name")?, d.required("value")?);
                    self.params.entry(name.value.clone()).or_insert_with(|| value.value.clone());
                }
                "include" => {
                    let inc = self.element(child)?;
                    inc.only_attrs(&["filename"])?;
                    let f = inc.required("filename")?;
                    el.children.extend(self.include(&inc, f)?);
                }
                _ => el.children.push(self.element(child)?),
            }
        }
        Ok(el)
    }

    /// The children of the included file's `<scene>`.
    fn include(&mut self, inc: &Element, f: &Attr) -> Result<Vec<Element>> {
        let path = inc.loc.dir().join(&f.value);
        if !path.is_file() {
            return Err(f.loc.error(format!("<include>: no file {}", path.display())));
        }
        let key = canonical(&path);
        if let Some(i) = self.stack.iter().position(|p| *p == key) {
            let chain: Vec<String> = self.stack[i..].iter().chain([&key]).map(|p| p.display().to_string()).collect();
            return Err(f.loc.error(format!("<include> cycle: {}", chain.join(" -> "))));
        }
        if self.stack.len() >= MAX_INCLUDE_DEPTH {
            return Err(f.loc.error(format!("<include> nested deeper than {MAX_INCLUDE_DEPTH} files")));
        }
        self.stack.push(key);
        let scene = read_scene_file(&path, self.params, self.stack);
        self.stack.pop();
        Ok(scene?.children)
    }
}

/// Replaces every `$name` in `value` by its parameter; `Err(name)` for the first without.
/// A `$` not followed by a name character stays as it is.
pub fn substitute(value: &str, params: &HashMap<String, String>) -> Result<String, String> {
    if !value.contains('$') {
        return Ok(value.to_string());
    }
    let mut out = String::with_capacity(value.len());
    let mut rest = value;
    while let Some(i) = rest.find('$') {
        out.push_str(&rest[..i]);
        let after = &rest[i + 1..];
        let n = after.find(|c: char| !(c.is_ascii_alphanumeric() || c == '_')).unwrap_or(after.len());
        if n == 0 {
            out.push('$');
        } else {
            let name = &after[..n];
            out.push_str(params.get(name).ok_or_else(|| name.to_string())?);
        }
        rest = &after[n..];
    }
    out.push_str(rest);
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parameters_are_substituted_by_name() {
        let p: HashMap<String, String> = [("spp".to_string(), "64".to_string()), ("s".to_string(), "x".to_string())].into();
        assert_eq!(substitute("$spp", &p).unwrap(), "64");
        assert_eq!(substitute("a $s, $spp$", &p).unwrap(), "a x, 64$");
        assert_eq!(substitute("$sp", &p).unwrap_err(), "sp");
        assert_eq!(substitute("no params", &p).unwrap(), "no params");
    }
}
