//! Validation of the `camera` table.

use super::messages::show_vec;
use super::{join, Cx, Seg};
use crate::error::SceneError;
use crate::scene::format::{default_up, CameraFile};
use crate::scene::Camera;
use glam::DVec3;

impl Cx<'_> {
    pub(super) fn camera(&self, c: &CameraFile) -> Result<Camera, SceneError> {
        let base = path!["camera"];
        if !(c.fov > 0.0 && c.fov < 180.0) {
            return Err(self.at(
                &join(&base, path!["fov"]),
                format!("camera `fov` = {} is outside (0, 180)", c.fov),
                "`fov` is the vertical field of view in degrees, greater than 0 and less than \
                 180; e.g. 45",
            ));
        }
        for (i, (&r, what)) in c.resolution.iter().zip(["width", "height"]).enumerate() {
            if r == 0 || r > Camera::MAX_SIDE {
                let problem = if r == 0 {
                    format!("camera `resolution` has a zero {what}")
                } else {
                    format!(
                        "camera `resolution` has a {what} of {r}, more than {}",
                        Camera::MAX_SIDE
                    )
                };
                return Err(self.at(
                    &join(&base, path!["resolution", i]),
                    problem,
                    format!(
                        "`resolution` is the image size in pixels, [width, height], each from 1 to {}; \
                         e.g. [512, 512]",
                        Camera::MAX_SIDE
                    ),
                ));
            }
        }
        let eye = DVec3::from_array(c.eye);
        let look_at = DVec3::from_array(c.look_at);
        let up = DVec3::from_array(c.up);
        let dir = look_at - eye;
        if dir.length_squared() == 0.0 {
            return Err(self.at(
                &join(&base, path!["look_at"]),
                format!("camera `look_at` {} is the same point as `eye`", show_vec(look_at)),
                "`look_at` is a point the camera looks at, so it must differ from `eye`",
            ));
        }
        let up_path = join(&base, path!["up"]);
        let given = self.exists(&up_path);
        let parallel = up.length_squared() == 0.0 || dir.normalize().cross(up.normalize()).length() < 1e-9;
        if parallel {
            let message = if up.length_squared() == 0.0 {
                "camera `up` is the zero vector".to_string()
            } else {
                format!(
                    "camera `up` {} is parallel to the view direction (look_at − eye = {})",
                    show_vec(up),
                    show_vec(dir)
                )
            };
            let hint = if given {
                "choose an `up` that is not along the line of sight, e.g. [0, 0, 1] when looking \
                 straight along the y axis"
                    .to_string()
            } else {
                format!(
                    "`up` defaults to {}, which is along the line of sight here: add an `up` \
                     that is not, e.g. `up = [0, 0, 1]`",
                    show_vec(DVec3::from_array(default_up()))
                )
            };
            return Err(self.at(&up_path, message, hint));
        }
        Ok(Camera {
            eye,
            look_at,
            up,
            fov_y_deg: c.fov,
            width: c.resolution[0],
            height: c.resolution[1],
        })
    }
}
