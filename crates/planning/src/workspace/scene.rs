//! A scene: the mounting plane and named boxes the arm must stay clear of, as a scene
//! file (TOML) gives them — `mounting_plane = true|false` and `[[box]]` tables with
//! `min = [x, y, z]`, `max = [x, y, z]` in metres and an optional `name`.

use std::path::{Path, PathBuf};

use collision::{Environment, Fixed, Shape};
use serde::Deserialize;
use toml::Spanned;
use toml_input::{InputError, Vec3};

use super::obstacles::{BoxObstacle, Obstacles};

/// The most boxes a scene file may hold: 1000. Every box is checked against every link
/// at every configuration the planners and the workspace map try (a 1000-box scene made
/// the workspace map 250 times slower).
pub const MAX_BOXES: usize = 1000;

/// The obstacles of a scene and each box's name: its `name`, or `box N` (N from 1 in
/// file order) where it has none. Names are unique.
#[derive(Debug, Clone, PartialEq)]
pub struct Scene {
    /// The mounting plane and the boxes.
    pub obstacles: Obstacles,
    /// The name of each box of `obstacles.boxes`, in the same order.
    pub names: Vec<String>,
}

impl Default for Scene {
    /// The mounting plane and no boxes (a scene file that says nothing).
    fn default() -> Scene {
        Scene {
            obstacles: Obstacles {
                mounting_plane: true,
                boxes: Vec::new(),
            },
            names: Vec::new(),
        }
    }
}

/// Why a scene cannot be read or a box cannot join it.
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    /// The scene file could not be read.
    #[error("cannot read {path}: {source}")]
    Read {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// The scene file is invalid (the error names file, line and key).
    #[error("{0}")]
    Input(#[from] InputError),
    /// A box whose corners are not finite, or not below one another on every axis.
    #[error("a box needs finite corners with min < max on every axis, got {min:?}..{max:?}")]
    BadBox {
        /// The lowest corner given \[m\].
        min: [f64; 3],
        /// The highest corner given \[m\].
        max: [f64; 3],
    },
    /// A box added under a name the scene already has.
    #[error("the scene already has a box named `{0}`")]
    TakenName(String),
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawScene {
    #[serde(default = "yes")]
    mounting_plane: bool,
    #[serde(default, rename = "box")]
    boxes: Vec<RawBox>,
}

fn yes() -> bool {
    true
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawBox {
    #[serde(default)]
    name: Option<Spanned<String>>,
    min: Spanned<Vec3>,
    max: Spanned<Vec3>,
}

/// The box from `min` to `max`: finite corners, `min < max` on every axis.
fn checked_box(min: [f64; 3], max: [f64; 3]) -> Result<BoxObstacle, SceneError> {
    if min.iter().chain(&max).any(|v| !v.is_finite()) || (0..3).any(|i| min[i] >= max[i]) {
        return Err(SceneError::BadBox { min, max });
    }
    Ok(BoxObstacle { min, max })
}

impl Scene {
    /// Reads a scene file's text; `file` names it in errors, which are located by line
    /// and key (a bad box at its `max`, or at its `min` when that is not finite; a bad
    /// or repeated name at the `name`, an unnamed box's repeated name at its `min`).
    pub fn from_toml_str(text: &str, file: &str) -> Result<Scene, InputError> {
        let src = toml_input::Source::new(text, file);
        let raw: RawScene = src.deserialize()?;
        if let Some(b) = raw.boxes.get(MAX_BOXES) {
            return Err(src.error_at(
                &format!("box[{MAX_BOXES}]"),
                &b.min,
                format!(
                    "the scene holds {} boxes, at most {MAX_BOXES} are checked",
                    raw.boxes.len()
                ),
            ));
        }
        let mut scene = Scene::default();
        scene.obstacles.mounting_plane = raw.mounting_plane;
        for (i, b) in raw.boxes.iter().enumerate() {
            let (min, max) = (b.min.get_ref().0, b.max.get_ref().0);
            let name = match &b.name {
                Some(n) => {
                    if let Some(why) = toml_input::bad_name(n.get_ref()) {
                        return Err(src.error_at(&format!("box[{i}].name"), n, why));
                    }
                    n.get_ref().clone()
                }
                None => format!("box {}", i + 1),
            };
            if scene.names.contains(&name) {
                let why = format!("two boxes are named `{name}`: names must be unique");
                return Err(match &b.name {
                    Some(n) => src.error_at(&format!("box[{i}].name"), n, why),
                    None => src.error_at(&format!("box[{i}].min"), &b.min, why),
                });
            }
            match checked_box(min, max) {
                Ok(obstacle) => {
                    scene.obstacles.boxes.push(obstacle);
                    scene.names.push(name);
                }
                Err(e) => {
                    let (key, at) = if min.iter().all(|v| v.is_finite()) {
                        ("max", &b.max)
                    } else {
                        ("min", &b.min)
                    };
                    return Err(src.error_at(&format!("box[{i}].{key}"), at, e.to_string()));
                }
            }
        }
        Ok(scene)
    }

    /// Reads the scene file at `path`.
    pub fn load(path: &Path) -> Result<Scene, SceneError> {
        let text = toml_input::read_text(path).map_err(|source| SceneError::Read {
            path: path.to_path_buf(),
            source,
        })?;
        Ok(Scene::from_toml_str(&text, &path.display().to_string())?)
    }

    /// Adds the box from `min` to `max` named `name` (the robot's deck, `deck`): refused
    /// when the box is not one, or the name is taken.
    pub fn add_box(&mut self, name: &str, min: [f64; 3], max: [f64; 3]) -> Result<(), SceneError> {
        let obstacle = checked_box(min, max)?;
        if self.names.iter().any(|n| n == name) {
            return Err(SceneError::TakenName(name.to_string()));
        }
        self.obstacles.boxes.push(obstacle);
        self.names.push(name.to_string());
        Ok(())
    }

    /// The scene as the collision checks see it: each box a fixed solid by its name.
    pub fn environment(&self) -> Environment {
        Environment {
            mounting_plane: self.obstacles.mounting_plane,
            fixed: self
                .obstacles
                .boxes
                .iter()
                .zip(&self.names)
                .map(|(b, name)| Fixed {
                    name: name.clone(),
                    shape: Shape::aabb(b.min, b.max),
                })
                .collect(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_scene_reads_its_plane_its_boxes_and_their_names() {
        let text = "mounting_plane = false\n\
                    [[box]]\nname = \"wall\"\nmin = [0.18, -0.095, 0.0]\nmax = [0.34, -0.085, 0.08]\n\
                    [[box]]\nmin = [-0.2, -0.2, -0.1]\nmax = [0.2, 0.2, 0.0]\n";
        let Ok(scene) = Scene::from_toml_str(text, "scene.toml") else {
            panic!("a valid scene");
        };
        assert!(!scene.obstacles.mounting_plane);
        assert_eq!(scene.names, ["wall", "box 2"]);
        assert_eq!(scene.obstacles.boxes[0].min, [0.18, -0.095, 0.0]);
        assert_eq!(scene.obstacles.boxes[1].max, [0.2, 0.2, 0.0]);
        let env = scene.environment();
        assert_eq!(env.fixed.len(), 2);
        assert_eq!(env.fixed[1].name, "box 2");
        assert!(!env.mounting_plane);
        // An empty file: the plane, no boxes.
        assert_eq!(
            Scene::from_toml_str("", "empty.toml").ok(),
            Some(Scene::default())
        );
    }

    #[test]
    fn a_bad_box_is_located_by_file_line_and_field() {
        let text = "[[box]]\nmin = [0, 0, 0]\nmax = [0.1, 0.1, 0.1]\n\n[[box]]\nmin = [0, 0, 0.2]\nmax = [0.1, 0.1, 0.1]\n";
        let Err(e) = Scene::from_toml_str(text, "scene.toml") else {
            panic!("max below min is refused");
        };
        assert_eq!(e.file, "scene.toml");
        assert_eq!(e.line, Some(7));
        assert_eq!(e.key.as_deref(), Some("box[1].max"));
        assert!(e.message.contains("min < max"), "{e}");
        // A repeated name, given and implied.
        let text = "[[box]]\nname = \"box 2\"\nmin = [0, 0, 0]\nmax = [1, 1, 1]\n\
                    [[box]]\nmin = [0, 0, 0]\nmax = [1, 1, 1]\n";
        let Err(e) = Scene::from_toml_str(text, "scene.toml") else {
            panic!("names are unique");
        };
        assert_eq!((e.line, e.key.as_deref()), (Some(6), Some("box[1].min")));
        // A key the format does not know.
        let Err(e) = Scene::from_toml_str(
            "[[box]]\nmin = [0, 0, 0]\nmax = [1, 1, 1]\ncolour = 1\n",
            "s.toml",
        ) else {
            panic!("unknown keys are refused");
        };
        assert_eq!(e.line, Some(4));
    }

    #[test]
    fn a_scene_of_more_boxes_than_the_limit_is_refused_with_the_count() {
        let many = |n: usize| {
            (0..n)
                .map(|i| {
                    let x = i as f64 * 0.01;
                    format!(
                        "[[box]]\nmin = [{x}, 1, 0]\nmax = [{}, 1.01, 0.01]\n",
                        x + 0.005
                    )
                })
                .collect::<String>()
        };
        let Ok(scene) = Scene::from_toml_str(&many(MAX_BOXES), "s.toml") else {
            panic!("{MAX_BOXES} boxes are accepted");
        };
        assert_eq!(scene.names.len(), MAX_BOXES);
        let Err(e) = Scene::from_toml_str(&many(MAX_BOXES + 5), "s.toml") else {
            panic!("more than {MAX_BOXES} boxes are refused");
        };
        let text = e.to_string();
        assert!(text.starts_with("s.toml:"), "{text}");
        assert!(text.contains(&format!("{} boxes", MAX_BOXES + 5)), "{text}");
        assert!(text.contains(&format!("at most {MAX_BOXES}")), "{text}");
    }

    #[test]
    fn a_deck_joins_under_its_name_once() {
        let mut scene = Scene::default();
        assert!(scene.add_box("deck", [0.0; 3], [0.1; 3]).is_ok());
        assert!(matches!(
            scene.add_box("deck", [0.0; 3], [0.2; 3]),
            Err(SceneError::TakenName(n)) if n == "deck"
        ));
        assert!(matches!(
            scene.add_box("other", [0.0, 0.0, f64::NAN], [0.2; 3]),
            Err(SceneError::BadBox { .. })
        ));
        assert_eq!(scene.names, ["deck"]);
        assert_eq!(scene.obstacles.boxes.len(), 1);
    }
}
