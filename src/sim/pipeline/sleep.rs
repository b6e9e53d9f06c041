//! Sleep and waking, by island.
//!
//! A piece is calm while its centre moves slower than [`SLEEP_SPEED`] and its farthest vertex
//! turns slower than that; an island whose pieces have all been calm for
//! [`SLEEP_TIME`](crate::sim::contact::SLEEP_TIME) goes to sleep (velocities zeroed, no longer
//! integrated). A sleeping piece wakes, with its whole island, when an awake piece comes within
//! reach of it: a piece hit by another wakes, and so does a piece whose support moves (the
//! support is awake and in its island).

use crate::sim::body::Body;
use crate::sim::contact::SLEEP_TIME;

/// Speed below which a piece counts as calm (m/s).
pub(crate) const SLEEP_SPEED: f64 = 0.01;

/// Whether `body` moves slowly enough to sleep.
fn is_calm(body: &Body) -> bool {
    body.velocity().length() < SLEEP_SPEED && body.angular_velocity().length() * body.radius() < SLEEP_SPEED
}

/// Wakes every piece of `island` if one of them is awake; returns whether the island is awake.
pub(crate) fn wake(bodies: &mut [Body], calm: &mut [f64], island: &[usize]) -> bool {
    if island.iter().all(|&i| bodies[i].asleep) {
        return false;
    }
    for &i in island {
        if bodies[i].asleep {
            bodies[i].asleep = false;
            calm[i] = 0.0;
        }
    }
    true
}

/// Advances the calm clocks of `island`'s pieces by `h` and puts the island to sleep once all
/// have been calm for the sleep time.
pub(crate) fn update(bodies: &mut [Body], calm: &mut [f64], island: &[usize], h: f64) {
    for &i in island {
        calm[i] = if is_calm(&bodies[i]) { calm[i] + h } else { 0.0 };
    }
    if island.iter().all(|&i| calm[i] >= SLEEP_TIME) {
        for &i in island {
            let body = &mut bodies[i];
            body.set_momenta(glam::DVec3::ZERO, glam::DVec3::ZERO);
            body.asleep = true;
        }
    }
}
