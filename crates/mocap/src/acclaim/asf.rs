//! ASF (Acclaim Skeleton File) parser: units, root, bone data and hierarchy.

use std::collections::HashMap;
use std::iter::Peekable;
use std::path::Path;

use super::lines::{finite, finite_array, last_line, significant_lines, Line};
use crate::MocapError;

/// A coordinate axis of the ASF's frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Axis {
    /// The x axis.
    X,
    /// The y axis.
    Y,
    /// The z axis.
    Z,
}

impl Axis {
    pub(super) fn index(self) -> usize {
        match self {
            Axis::X => 0,
            Axis::Y => 1,
            Axis::Z => 2,
        }
    }
}

/// The order in which rotations about the three axes are applied, first letter
/// first: `XYZ` rotates about x, then y, then z.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct AxisOrder(pub [Axis; 3]);

impl AxisOrder {
    /// x, then y, then z: the ASF default.
    pub const XYZ: AxisOrder = AxisOrder([Axis::X, Axis::Y, Axis::Z]);

    /// A permutation of `XYZ`, any case.
    pub fn parse(token: &str) -> Option<AxisOrder> {
        let axes: Vec<Axis> = token
            .chars()
            .map(|c| match c.to_ascii_uppercase() {
                'X' => Some(Axis::X),
                'Y' => Some(Axis::Y),
                'Z' => Some(Axis::Z),
                _ => None,
            })
            .collect::<Option<_>>()?;
        let order: [Axis; 3] = axes.try_into().ok()?;
        let distinct = order[0] != order[1] && order[1] != order[2] && order[0] != order[2];
        distinct.then_some(AxisOrder(order))
    }
}

/// One degree of freedom of a bone (`dof`) or of the root (`order`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Dof {
    /// Rotation about x.
    Rx,
    /// Rotation about y.
    Ry,
    /// Rotation about z.
    Rz,
    /// Translation along x.
    Tx,
    /// Translation along y.
    Ty,
    /// Translation along z.
    Tz,
    /// Change of bone length.
    L,
}

impl Dof {
    /// The dof of an ASF token (`rx` ... `tz`, `l`), any case.
    pub fn parse(token: &str) -> Option<Dof> {
        Some(match token.to_ascii_lowercase().as_str() {
            "rx" => Dof::Rx,
            "ry" => Dof::Ry,
            "rz" => Dof::Rz,
            "tx" => Dof::Tx,
            "ty" => Dof::Ty,
            "tz" => Dof::Tz,
            "l" => Dof::L,
            _ => return None,
        })
    }

    /// Whether the dof is an angle (converted by the angle unit).
    pub fn is_rotation(self) -> bool {
        matches!(self, Dof::Rx | Dof::Ry | Dof::Rz)
    }
}

/// The unit of the angles in the ASF and its AMC files (`:units angle`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AngleUnit {
    /// Degrees (`deg`).
    Degrees,
    /// Radians (`rad`).
    Radians,
}

impl AngleUnit {
    fn parse(token: &str) -> Option<AngleUnit> {
        match token.to_ascii_lowercase().as_str() {
            "deg" | "degree" | "degrees" => Some(AngleUnit::Degrees),
            "rad" | "radian" | "radians" => Some(AngleUnit::Radians),
            _ => None,
        }
    }

    /// `value` in radians.
    pub fn to_radians(self, value: f64) -> f64 {
        match self {
            AngleUnit::Degrees => value.to_radians(),
            AngleUnit::Radians => value,
        }
    }
}

/// The `:root` section.
#[derive(Clone, Debug, PartialEq)]
pub struct Root {
    /// Channels of the AMC `root` line, in file order (e.g. `TX TY TZ RX RY RZ`);
    /// the rotations are applied in this order too.
    pub order: Vec<Dof>,
    /// Rotation order of `orientation`.
    pub axis: AxisOrder,
    /// Added to the root translation of every frame (file units).
    pub position: [f64; 3],
    /// Rest orientation of the root, radians: it plays the part of a bone's `axis`.
    pub orientation: [f64; 3],
}

/// One bone of the `:bonedata` section.
#[derive(Clone, Debug, PartialEq)]
pub struct Bone {
    /// The `id` as written, if any.
    pub id: Option<i64>,
    /// The bone's name: its AMC lines and its track are named after it.
    pub name: String,
    /// Unit vector, world frame at rest (the file's vector, normalised).
    pub direction: [f64; 3],
    /// File units.
    pub length: f64,
    /// Angles (radians) of the rotation C whose columns are the bone's local axes in
    /// world coordinates; `axis_order` composes them.
    pub axis: [f64; 3],
    /// Order in which `axis` composes.
    pub axis_order: AxisOrder,
    /// Channels of the bone's AMC lines, in order; rotations are applied in this order.
    pub dofs: Vec<Dof>,
    /// One `(min, max)` per dof, as written (ASF angle unit); empty when the file gives none.
    pub limits: Vec<(f64, f64)>,
    /// Index of the parent in [`Skeleton::bones`]; `None` for a child of the root.
    pub parent: Option<usize>,
    /// Line of the bone's `begin`, to point at it in later errors.
    pub line: usize,
}

/// A parsed ASF file.
#[derive(Clone, Debug, PartialEq)]
pub struct Skeleton {
    /// `:version`, if given.
    pub version: Option<String>,
    /// `:name`, if given.
    pub name: Option<String>,
    /// `:units length`: file units per base unit of length (see `read_asf_amc`).
    pub length_unit: f64,
    /// `:units angle`, for the ASF itself and the default of its AMC files.
    pub angle_unit: AngleUnit,
    /// The `:documentation` lines.
    pub documentation: Vec<String>,
    /// The `:root` section.
    pub root: Root,
    /// In file order.
    pub bones: Vec<Bone>,
    /// Bone indices with every parent before its children.
    order: Vec<usize>,
}

/// `:units length` that a file may give: file units per base unit (cm or inch), so that a
/// metre is between a micrometre's and a kilometre's worth of units, as `--units` allows.
pub const UNITS_LENGTH: pointlight_skeleton::ranges::Bounds =
    pointlight_skeleton::ranges::Bounds { min: 1e-4, max: 1e4, unit: "" };

impl Skeleton {
    /// Index in [`Skeleton::bones`] of the bone named `name`.
    pub fn bone_index(&self, name: &str) -> Option<usize> {
        self.bones.iter().position(|b| b.name == name)
    }

    /// Bone indices with every parent before its children.
    pub fn order(&self) -> &[usize] {
        &self.order
    }

    /// Values per AMC frame: the root's channels, then each bone's dofs.
    pub fn channel_count(&self) -> usize {
        self.root.order.len() + self.bones.iter().map(|b| b.dofs.len()).sum::<usize>()
    }

    /// First channel of each bone within a frame of values.
    pub(super) fn channel_offsets(&self) -> Vec<usize> {
        self.bones
            .iter()
            .scan(self.root.order.len(), |next, bone| {
                let first = *next;
                *next += bone.dofs.len();
                Some(first)
            })
            .collect()
    }
}

/// Parses an ASF file. Every fault is reported with `path` and its line.
///
/// Sections other than the spec's (and keywords inside a bone or root block that
/// the spec does not define, such as Vicon's `bodymass`) are skipped.
pub fn parse_asf(text: &str, path: &Path) -> Result<Skeleton, MocapError> {
    AsfParser { lines: significant_lines(text).peekable(), path, end: last_line(text) }.parse()
}

struct AsfParser<'a, I: Iterator<Item = Line<'a>>> {
    lines: Peekable<I>,
    path: &'a Path,
    end: usize,
}

struct Hierarchy {
    line: usize,
    /// Per bone: `None` if the hierarchy never names it as a child, `Some(None)` for
    /// a child of the root, `Some(Some(p))` for a child of bone `p`.
    parents: Vec<Option<Option<usize>>>,
}

/// Length and angle units of a file without `:units`.
const DEFAULT_UNITS: (f64, AngleUnit) = (1.0, AngleUnit::Degrees);

fn angle_unit(units: &Option<(f64, AngleUnit)>) -> AngleUnit {
    units.unwrap_or(DEFAULT_UNITS).1
}

fn is_section(line: &Line) -> bool {
    line.text.starts_with(':')
}

impl<'a, I: Iterator<Item = Line<'a>>> AsfParser<'a, I> {
    fn error(&self, line: usize, message: impl Into<String>) -> MocapError {
        MocapError::syntax(message).at_line(self.path, Some(line))
    }

    fn value_error(&self, line: usize, message: impl Into<String>) -> MocapError {
        MocapError::value(message).at_line(self.path, Some(line))
    }

    /// The next line of the current section, if the section goes on.
    fn next_in_section(&mut self) -> Option<Line<'a>> {
        self.lines.next_if(|line| !is_section(line))
    }

    fn parse(mut self) -> Result<Skeleton, MocapError> {
        let mut version = None;
        let mut name = None;
        let mut units = None;
        let mut documentation = Vec::new();
        let mut root = None;
        let mut bones = None;
        let mut hierarchy = None;
        while let Some(line) = self.lines.next() {
            let (keyword, rest) = line.text.split_once(char::is_whitespace).unwrap_or((line.text, ""));
            let rest = rest.trim();
            if !keyword.starts_with(':') {
                return Err(self.error(line.number, format!("expected a ':section' keyword, found '{keyword}'")));
            }
            let keyword = keyword.to_ascii_lowercase();
            let seen = match keyword.as_str() {
                ":version" => version.replace(rest.to_owned()).is_some(),
                ":name" => name.replace(rest.to_owned()).is_some(),
                ":units" if root.is_some() || bones.is_some() => {
                    return Err(
                        self.error(line.number, ":units must come before :root and :bonedata (their angles use it)")
                    );
                }
                ":units" => units.replace(self.units()?).is_some(),
                ":documentation" => {
                    while let Some(doc) = self.next_in_section() {
                        documentation.push(doc.text.to_owned());
                    }
                    false
                }
                ":root" => root.replace(self.root(angle_unit(&units))?).is_some(),
                ":bonedata" => bones.replace(self.bones(angle_unit(&units))?).is_some(),
                ":hierarchy" => {
                    let known = bones.as_deref().unwrap_or_default();
                    hierarchy.replace(self.hierarchy(line.number, known)?).is_some()
                }
                _ => {
                    while self.next_in_section().is_some() {}
                    false
                }
            };
            if seen {
                return Err(self.error(line.number, format!("second {keyword} section")));
            }
        }
        let root = root.ok_or_else(|| self.error(self.end, "no :root section (reached end of file)"))?;
        let hierarchy = hierarchy.ok_or_else(|| self.error(self.end, "no :hierarchy section (reached end of file)"))?;
        let mut bones = bones.unwrap_or_default();
        let order = self.attach(&mut bones, hierarchy)?;
        let (length_unit, angle_unit) = units.unwrap_or(DEFAULT_UNITS);
        Ok(Skeleton { version, name, length_unit, angle_unit, documentation, root, bones, order })
    }

    /// `:units`: name/value pairs; `length` and `angle` matter, others are skipped.
    fn units(&mut self) -> Result<(f64, AngleUnit), MocapError> {
        let (mut length, mut angle) = DEFAULT_UNITS;
        while let Some(line) = self.next_in_section() {
            let tokens: Vec<&str> = line.text.split_whitespace().collect();
            let pairs = tokens.chunks_exact(2);
            if !pairs.remainder().is_empty() {
                return Err(self.error(line.number, "':units' expects 'name value' pairs"));
            }
            for pair in pairs {
                match pair[0].to_ascii_lowercase().as_str() {
                    "length" => {
                        length = finite(pair[1], "units length", self.path, line.number)?;
                        UNITS_LENGTH
                            .check(length)
                            .map_err(|m| self.value_error(line.number, format!("units length {m}")))?;
                    }
                    "angle" => {
                        angle = AngleUnit::parse(pair[1]).ok_or_else(|| {
                            self.error(line.number, format!("units angle must be 'deg' or 'rad', found '{}'", pair[1]))
                        })?;
                    }
                    _ => {}
                }
            }
        }
        Ok((length, angle))
    }

    fn root(&mut self, angle: AngleUnit) -> Result<Root, MocapError> {
        let mut root = Root { order: Vec::new(), axis: AxisOrder::XYZ, position: [0.0; 3], orientation: [0.0; 3] };
        while let Some(line) = self.next_in_section() {
            let tokens: Vec<&str> = line.text.split_whitespace().collect();
            match tokens[0].to_ascii_lowercase().as_str() {
                "order" => {
                    root.order = self.dofs(&tokens[1..], line.number, "root order")?;
                    if root.order.contains(&Dof::L) {
                        return Err(self.error(line.number, "root order cannot hold a length dof 'l'"));
                    }
                }
                "axis" => root.axis = self.axis_order(&tokens[1..], line.number, "root axis")?,
                "position" => root.position = finite_array(&tokens[1..], "root position", self.path, line.number)?,
                "orientation" => {
                    let degrees = finite_array(&tokens[1..], "root orientation", self.path, line.number)?;
                    root.orientation = degrees.map(|v| angle.to_radians(v));
                }
                _ => {}
            }
        }
        Ok(root)
    }

    fn axis_order(&self, tokens: &[&str], line: usize, what: &str) -> Result<AxisOrder, MocapError> {
        match tokens {
            [token] => AxisOrder::parse(token)
                .ok_or_else(|| self.error(line, format!("{what}: '{token}' is not an order of X, Y and Z"))),
            _ => Err(self.error(line, format!("{what}: expected one rotation order such as XYZ"))),
        }
    }

    fn dofs(&self, tokens: &[&str], line: usize, what: &str) -> Result<Vec<Dof>, MocapError> {
        let mut dofs = Vec::with_capacity(tokens.len().min(7));
        for token in tokens {
            let dof = Dof::parse(token).ok_or_else(|| {
                self.error(line, format!("{what}: unknown degree of freedom '{token}' (expected rx ry rz tx ty tz l)"))
            })?;
            if dofs.contains(&dof) {
                return Err(self.error(line, format!("{what}: '{token}' is listed twice")));
            }
            dofs.push(dof);
        }
        Ok(dofs)
    }

    /// `:bonedata`: a sequence of `begin ... end` blocks.
    fn bones(&mut self, angle: AngleUnit) -> Result<Vec<Bone>, MocapError> {
        let mut bones: Vec<Bone> = Vec::new();
        // Each name's line, so that a file of many bones is read in linear time.
        let mut lines: HashMap<String, usize> = HashMap::new();
        while let Some(line) = self.next_in_section() {
            if !line.text.eq_ignore_ascii_case("begin") {
                return Err(self.error(line.number, format!("expected 'begin' of a bone, found '{}'", line.text)));
            }
            let bone = self.bone(line.number, angle)?;
            if let Some(first) = lines.insert(bone.name.clone(), bone.line) {
                return Err(
                    self.error(bone.line, format!("bone '{}' is defined twice (first at line {first})", bone.name))
                );
            }
            bones.push(bone);
        }
        Ok(bones)
    }

    fn bone(&mut self, begin: usize, angle: AngleUnit) -> Result<Bone, MocapError> {
        let mut id = None;
        let mut name = None;
        let mut direction = None;
        let mut length = None;
        let mut axis = ([0.0; 3], AxisOrder::XYZ);
        let mut dofs = Vec::new();
        let mut limits: Option<(usize, Vec<(f64, f64)>)> = None;
        loop {
            let Some(line) = self.next_in_section() else {
                let at = self.lines.peek().map_or(self.end, |l| l.number);
                return Err(self.error(at, format!("bone block opened at line {begin} has no 'end'")));
            };
            let tokens: Vec<&str> = line.text.split_whitespace().collect();
            let args = &tokens[1..];
            match tokens[0].to_ascii_lowercase().as_str() {
                "end" => break,
                "id" => match args {
                    [token] => {
                        let value = token.parse::<i64>();
                        id =
                            Some(value.map_err(|_| {
                                self.error(line.number, format!("bone id: '{token}' is not an integer"))
                            })?);
                    }
                    _ => return Err(self.error(line.number, "bone id: expected one integer")),
                },
                "name" => match args {
                    [token] if token.eq_ignore_ascii_case("root") => {
                        return Err(self.error(line.number, "a bone cannot be named 'root': the name is reserved"));
                    }
                    [token] => name = Some((*token).to_owned()),
                    _ => return Err(self.error(line.number, "bone name: expected one word")),
                },
                "direction" => {
                    direction = Some((line.number, finite_array(args, "bone direction", self.path, line.number)?))
                }
                "length" => {
                    let [value] = finite_array(args, "bone length", self.path, line.number)?;
                    if value < 0.0 {
                        return Err(
                            self.value_error(line.number, format!("bone length must not be negative, found {value}"))
                        );
                    }
                    length = Some(value);
                }
                "axis" => {
                    if args.len() != 4 {
                        return Err(
                            self.error(line.number, "bone axis: expected three angles and an order, e.g. '0 0 20 XYZ'")
                        );
                    }
                    let angles = finite_array(&args[..3], "bone axis", self.path, line.number)?;
                    let order = self.axis_order(&args[3..], line.number, "bone axis")?;
                    axis = (angles.map(|v| angle.to_radians(v)), order);
                }
                "dof" => dofs = self.dofs(args, line.number, "bone dof")?,
                "limits" => limits = Some((line.number, self.limits(line)?)),
                _ => {}
            }
        }
        let name = name.ok_or_else(|| self.error(begin, "bone has no name"))?;
        let (direction_line, direction) =
            direction.ok_or_else(|| self.error(begin, format!("bone '{name}' has no direction")))?;
        let length = length.ok_or_else(|| self.error(begin, format!("bone '{name}' has no length")))?;
        let norm = direction.iter().map(|v| v * v).sum::<f64>().sqrt();
        if norm == 0.0 && length > 0.0 {
            return Err(
                self.value_error(direction_line, format!("bone '{name}' has a zero direction but length {length}"))
            );
        }
        let direction = if norm > 0.0 { direction.map(|v| v / norm) } else { direction };
        let limits = match limits {
            Some((line, limits)) if limits.len() != dofs.len() => {
                return Err(
                    self.error(line, format!("bone '{name}' has {} dofs but {} limits", dofs.len(), limits.len()))
                );
            }
            Some((_, limits)) => limits,
            None => Vec::new(),
        };
        Ok(Bone {
            id,
            name,
            direction,
            length,
            axis: axis.0,
            axis_order: axis.1,
            dofs,
            limits,
            parent: None,
            line: begin,
        })
    }

    /// `limits (min max)` pairs, on the keyword's line and on the lines after it
    /// that start with `(`. Infinite bounds (`-inf inf`) are allowed.
    fn limits(&mut self, first: Line<'a>) -> Result<Vec<(f64, f64)>, MocapError> {
        let mut pairs = Vec::new();
        let mut text = first.text["limits".len()..].trim();
        let mut number = first.number;
        loop {
            while !text.is_empty() {
                let inner = text.strip_prefix('(').and_then(|t| t.split_once(')'));
                let Some((inner, rest)) = inner else {
                    return Err(self.error(number, format!("limits: expected '(min max)', found '{text}'")));
                };
                let bounds: Vec<&str> = inner.split_whitespace().collect();
                let [low, high] = bounds[..] else {
                    return Err(self.error(number, format!("limits: expected two numbers in '({inner})'")));
                };
                let bound = |token: &str| {
                    token
                        .parse::<f64>()
                        .ok()
                        .filter(|v| !v.is_nan())
                        .ok_or_else(|| self.error(number, format!("limits: '{token}' is not a number")))
                };
                pairs.push((bound(low)?, bound(high)?));
                text = rest.trim_start();
            }
            match self.lines.next_if(|line| line.text.starts_with('(')) {
                Some(line) => (text, number) = (line.text, line.number),
                None => return Ok(pairs),
            }
        }
    }

    /// `:hierarchy`: `begin`, lines `parent child...`, `end`. Returns each bone's parent.
    fn hierarchy(&mut self, start: usize, bones: &[Bone]) -> Result<Hierarchy, MocapError> {
        let index: HashMap<&str, usize> = bones.iter().enumerate().map(|(i, b)| (b.name.as_str(), i)).collect();
        let mut parents: Vec<Option<Option<usize>>> = vec![None; bones.len()];
        match self.next_in_section() {
            Some(line) if line.text.eq_ignore_ascii_case("begin") => {}
            Some(line) => {
                return Err(self.error(line.number, format!("expected 'begin' of :hierarchy, found '{}'", line.text)))
            }
            None => return Err(self.error(start, ":hierarchy has no 'begin'")),
        }
        loop {
            let Some(line) = self.next_in_section() else {
                let at = self.lines.peek().map_or(self.end, |l| l.number);
                return Err(self.error(at, format!(":hierarchy opened at line {start} has no 'end'")));
            };
            if line.text.eq_ignore_ascii_case("end") {
                break;
            }
            let mut tokens = line.text.split_whitespace();
            let parent_name = tokens.next().unwrap_or_default();
            let parent =
                if parent_name == "root" {
                    None
                } else {
                    Some(*index.get(parent_name).ok_or_else(|| {
                        self.error(line.number, format!("hierarchy names unknown bone '{parent_name}'"))
                    })?)
                };
            for child_name in tokens {
                let &child = index
                    .get(child_name)
                    .ok_or_else(|| self.error(line.number, format!("hierarchy names unknown bone '{child_name}'")))?;
                if parent == Some(child) {
                    return Err(self.error(line.number, format!("bone '{child_name}' is its own parent")));
                }
                if parents[child].replace(parent).is_some() {
                    return Err(self.error(line.number, format!("bone '{child_name}' is given a second parent")));
                }
            }
        }
        Ok(Hierarchy { line: start, parents })
    }

    /// Sets each bone's parent and orders bones parents first, walking down from
    /// the root; a bone the walk never reaches (left out of the hierarchy, or in a
    /// cycle) is an error.
    fn attach(&self, bones: &mut [Bone], hierarchy: Hierarchy) -> Result<Vec<usize>, MocapError> {
        let mut children: Vec<Vec<usize>> = vec![Vec::new(); bones.len()];
        let mut order: Vec<usize> = Vec::with_capacity(bones.len());
        for (i, parent) in hierarchy.parents.iter().enumerate() {
            match parent {
                Some(Some(p)) => children[*p].push(i),
                Some(None) => order.push(i),
                None => {}
            }
        }
        let mut next = 0;
        while next < order.len() {
            order.extend_from_slice(&children[order[next]]);
            next += 1;
        }
        let mut reached = vec![false; bones.len()];
        order.iter().for_each(|&i| reached[i] = true);
        if let Some(lost) = reached.iter().position(|r| !r) {
            return Err(self.error(
                bones[lost].line,
                format!(
                    "bone '{}' is not attached to the root in :hierarchy (line {})",
                    bones[lost].name, hierarchy.line
                ),
            ));
        }
        for (bone, parent) in bones.iter_mut().zip(hierarchy.parents) {
            bone.parent = parent.flatten();
        }
        Ok(order)
    }
}
