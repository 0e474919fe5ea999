//! The page's view: the scene's camera orbited about a pivot and zoomed.

use glam::DVec3;
use shade_render::load::CameraSetup;

/// The point the camera orbits: where its forward ray passes closest to
/// the world origin (at least half a unit ahead).
pub(crate) fn pivot(cam: &CameraSetup) -> DVec3 {
    let t = (-cam.position).dot(cam.forward);
    let t = if t.is_finite() { t.max(0.5) } else { 5.0 };
    cam.position + cam.forward * t
}

/// A view: `yaw` and `pitch` (radians) turn the camera about the pivot
/// (yaw about the world's y axis), `zoom` scales its distance (below 1 is
/// closer). The scene's own camera at 0, 0, 1, exactly.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct View {
    pub yaw: f64,
    pub pitch: f64,
    pub zoom: f64,
}

impl View {
    /// Reads `yaw=..&pitch=..&zoom=..`; missing or non-finite values are
    /// the scene's, zoom is kept within [0.05, 20] and pitch within ±1.5.
    pub fn from_query(query: &str) -> View {
        let mut v = View { yaw: 0.0, pitch: 0.0, zoom: 1.0 };
        for pair in query.split('&') {
            let (k, val) = pair.split_once('=').unwrap_or((pair, ""));
            let Ok(x) = val.parse::<f64>() else { continue };
            if !x.is_finite() {
                continue;
            }
            match k {
                "yaw" => v.yaw = x,
                "pitch" => v.pitch = x.clamp(-1.5, 1.5),
                "zoom" => v.zoom = x.clamp(0.05, 20.0),
                _ => {}
            }
        }
        v
    }

    pub fn camera(&self, base: &CameraSetup, pivot: DVec3) -> CameraSetup {
        if self.yaw == 0.0 && self.pitch == 0.0 && self.zoom == 1.0 {
            return *base;
        }
        let offset = base.position - pivot;
        let r = offset.length().max(1e-6);
        let el = (offset.y / r).clamp(-1.0, 1.0).asin();
        let az = offset.x.atan2(offset.z);
        let el = (el + self.pitch).clamp(-1.55, 1.55);
        let az = az + self.yaw;
        let d = r * self.zoom;
        let position = pivot + DVec3::new(el.cos() * az.sin(), el.sin(), el.cos() * az.cos()) * d;
        let forward = (pivot - position).normalize_or(DVec3::NEG_Z);
        let right = forward.cross(DVec3::Y).normalize_or(DVec3::X);
        let up = right.cross(forward);
        CameraSetup { position, forward, right, up, ..*base }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cam() -> CameraSetup {
        let position = DVec3::new(0.0, 2.0, 6.0);
        let forward = (DVec3::new(0.0, 0.5, 0.0) - position).normalize();
        let right = forward.cross(DVec3::Y).normalize();
        CameraSetup {
            position,
            forward,
            right,
            up: right.cross(forward),
            tan_half_fov: 0.4,
            width: 8,
            height: 8,
            background: DVec3::ZERO,
        }
    }

    #[test]
    fn the_default_view_is_the_scene_camera() {
        let c = cam();
        let v = View::from_query("yaw=0&pitch=0&zoom=1");
        let got = v.camera(&c, pivot(&c));
        assert_eq!(got.position, c.position);
        assert_eq!(got.forward, c.forward);
    }

    #[test]
    fn orbit_keeps_the_distance_and_looks_at_the_pivot() {
        let c = cam();
        let p = pivot(&c);
        let got = View { yaw: 1.0, pitch: 0.2, zoom: 0.5 }.camera(&c, p);
        let d0 = (c.position - p).length();
        assert!(((got.position - p).length() - 0.5 * d0).abs() < 1e-9);
        assert!((got.forward - (p - got.position).normalize()).length() < 1e-9);
        assert!(got.right.dot(got.forward).abs() < 1e-9 && got.up.dot(got.forward).abs() < 1e-9);
    }

    #[test]
    fn bad_query_values_are_ignored_or_clamped() {
        let v = View::from_query("yaw=nan&pitch=9&zoom=0&x");
        assert_eq!(v, View { yaw: 0.0, pitch: 1.5, zoom: 0.05 });
    }
}
