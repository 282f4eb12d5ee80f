//! physics/plant/sensors: filling the output ports after a step.
//!
//! Owns: the height sensors (downward ray casts from each node and from the payload centre,
//! ground colliders only), the per-string measurements, body states, centre of mass, the
//! heading velocity of thesis eq. 6.1 and the contact-face estimate.

use super::{v64, Plant, PAYLOAD};
use crate::physics::geometry::Anchor;
use crate::physics::geometry::{self, V3};
use crate::physics::laws;
use crate::physics::ports::PortId;
use rapier3d::prelude::*;

impl Plant {
    /// Recomputes every output port from the current state.
    pub(super) fn refresh_outputs(&mut self) {
        self.gather();
        let o = self.outs.clone();
        self.set(o.time, &[self.time]);
        let mut heights = [0.0; 13];
        for (i, h) in heights.iter_mut().enumerate() {
            *h = self.ray_height(self.pts[if i < 12 { i } else { PAYLOAD }]);
        }
        for (n, h) in heights.iter().take(12).enumerate() {
            let p = self.pts[n];
            self.set_row(o.node_pos, n, &p);
            self.out[o.node_height.offset + n] = *h;
        }
        self.out[o.payload_height.offset] = heights[12];
        self.string_outputs(&o, &heights);
        self.body_outputs(&o);
        self.contact_outputs(&o, &heights);
    }

    fn string_outputs(&mut self, o: &crate::physics::layout::Outs, heights: &[f64; 13]) {
        for i in 0..self.strings.len() {
            let s = self.strings[i];
            let (l, u, rate) = self.measure(&s);
            let rest = self.motors[i].rest;
            self.out[o.length.offset + i] = l;
            self.out[o.rest.offset + i] = rest;
            self.out[o.tension.offset + i] = laws::string_force(self.k, self.c, l, rest, rate);
            self.out[o.rate.offset + i] = rate;
            self.out[o.rest_rate.offset + i] = self.motors[i].velocity;
            self.set_row(o.dir, i, &u);
            let at = |a: Anchor| match a {
                Anchor::Node(n) => heights[n],
                Anchor::Payload(_) => heights[12],
            };
            self.out[o.height.offset + i] = 0.5 * (at(s.a) + at(s.b));
        }
    }

    fn body_outputs(&mut self, o: &crate::physics::layout::Outs) {
        let mut com = [0.0; 3];
        let mut vcom = [0.0; 3];
        let mut max_speed: f64 = 0.0;
        for si in 0..self.struts.len() {
            let b = &self.world.bodies[self.struts[si]];
            let (p, v, w) = (v64(b.translation()), v64(b.linvel()), v64(b.angvel()));
            com = geometry::add(com, geometry::scale(p, self.strut_mass));
            vcom = geometry::add(vcom, geometry::scale(v, self.strut_mass));
            max_speed = max_speed.max(geometry::norm(v));
            self.set_row(o.strut_pos, si, &p);
            self.set_row(o.strut_vel, si, &v);
            self.set_row(o.strut_angvel, si, &w);
        }
        let b = &self.world.bodies[self.payload];
        let (p, v, w) = (v64(b.translation()), v64(b.linvel()), v64(b.angvel()));
        let r = b.rotation();
        let q = [r.w as f64, r.x as f64, r.y as f64, r.z as f64];
        max_speed = max_speed.max(geometry::norm(v));
        self.set(o.payload_pos, &p);
        self.set(o.payload_vel, &v);
        self.set(o.payload_quat, &q);
        self.set(o.payload_angvel, &w);
        let total = self.strut_mass * self.struts.len() as f64 + self.payload_mass;
        com = geometry::scale(geometry::add(com, geometry::scale(p, self.payload_mass)), 1.0 / total);
        vcom = geometry::scale(geometry::add(vcom, geometry::scale(v, self.payload_mass)), 1.0 / total);
        self.set(o.com_pos, &com);
        self.set(o.com_vel, &vcom);
        self.set(o.max_speed, &[max_speed]);
        let hv = match self.prev_com {
            Some(prev) => geometry::dot(self.heading(), geometry::sub(com, prev)) / self.dt,
            None => 0.0,
        };
        self.set(o.heading_vel, &[hv]);
        self.prev_com = Some(com);
    }

    /// The unit heading vector from the `heading` input (zero if the input is zero).
    fn heading(&self) -> V3 {
        let r = self.ins.heading.range();
        let v = [self.inp[r.start], self.inp[r.start + 1], self.inp[r.start + 2]];
        let n = geometry::norm(v);
        if n > 0.0 && n.is_finite() {
            geometry::scale(v, 1.0 / n)
        } else {
            [0.0; 3]
        }
    }

    fn contact_outputs(&mut self, o: &crate::physics::layout::Outs, heights: &[f64; 13]) {
        let mut best = 0;
        let mut best_sum = f64::INFINITY;
        for (fi, f) in self.faces.iter().enumerate() {
            let s = heights[f[0]] + heights[f[1]] + heights[f[2]];
            if s < best_sum {
                best_sum = s;
                best = fi;
            }
        }
        let f = self.faces[best];
        self.set(o.face, &[best as f64]);
        self.set(o.face_nodes, &[f[0] as f64, f[1] as f64, f[2] as f64]);
        self.set(o.face_closed, &[if best < 8 { 1.0 } else { 0.0 }]);
    }

    /// Distance from `p` straight down to the first ground collider, or the ray range.
    fn ray_height(&self, p: V3) -> f64 {
        let ray = Ray::new(Vector::new(p[0] as f32, p[1] as f32, p[2] as f32), Vector::new(0.0, -1.0, 0.0));
        let range = self.ray_range as f32;
        match self.world.cast_ray(&ray, range, true, QueryFilter::only_fixed()) {
            Some((_, toi)) => toi as f64,
            None => self.ray_range,
        }
    }

    fn set(&mut self, id: PortId, v: &[f64]) {
        self.out[id.range()].copy_from_slice(v);
    }

    fn set_row(&mut self, id: PortId, row: usize, v: &[f64]) {
        let s = id.offset + row * v.len();
        self.out[s..s + v.len()].copy_from_slice(v);
    }
}
