//! [`GraspMatrixPredictor`], the paper's prediction (III.E): each particle moves with its own
//! contacts through the grasp matrix, one solve per group of equal contact lists.

use rayon::prelude::*;

use super::context::PredictContext;
use super::groups::ContactGroups;
use super::predictor::Predictor;
use crate::filter::grasp::GraspSolver;
use crate::pose::Pose;
use crate::Result;

/// The paper's prediction: each particle moves with its contacts through the grasp matrix.
///
/// Particles with equal contact lists ([`super::groups`]) share one solve: the group's
/// representative (its lowest particle index) is solved as the paper says, with its own
/// surface normals and centre, and every particle of the group moves by the same world-frame
/// rigid motion, `T_WO ← M · T_WO`. The representative's result is exactly the per-particle
/// one; another member's differs from its own solve only through its surface normals (the
/// members' poses differ by the cloud's spread, ~1° in a converged cloud, and the normals
/// weigh only the sliding contacts' tangential part and decide the unilateral test) and the
/// second-order effect of the twist's centre (`|ω|²·|Δo|`, ~10⁻⁹ m per step): the
/// least-squares rigid motion of shared contact points does not depend on where the object
/// is. A converged cloud of 10,000 particles has ~130 groups, so the prediction costs about
/// as much as for 130 particles.
#[derive(Clone, Debug, Default)]
pub struct GraspMatrixPredictor {
    /// The least-squares solver.
    pub solver: GraspSolver,
    /// Scratch: the groups of the last prediction.
    groups: ContactGroups,
    /// Scratch: each group's contact count and motion (`None`: no motion).
    motions: Vec<(u32, Option<Pose>)>,
}

impl GraspMatrixPredictor {
    /// With the given solver.
    pub fn new(solver: GraspSolver) -> Self {
        Self {
            solver,
            ..Self::default()
        }
    }
}

impl Predictor for GraspMatrixPredictor {
    fn name(&self) -> &str {
        "grasp-matrix"
    }

    fn predict(
        &mut self,
        ctx: &PredictContext<'_>,
        particles: &mut [Pose],
        contacts: &mut Vec<u32>,
    ) -> Result<()> {
        ctx.check(particles.len())?;
        contacts.clear();
        contacts.resize(particles.len(), 0);
        if ctx.pairs.is_empty() {
            // No pairs: no contacts, no motion.
            return Ok(());
        }
        let solver = self.solver;
        let slip_budget_m = solver.slip_speed_m_per_s * (ctx.t_now - ctx.t_before).max(0.0);
        self.groups.assign(ctx, particles.len());
        // Each group and each particle is independent and no randomness is used: the
        // parallel loops give the same bits as sequential ones.
        let poses: &[Pose] = particles;
        self.motions.clear();
        self.motions
            .par_extend(self.groups.representatives().par_iter().map_init(
                Vec::new,
                |buffer, &rep| {
                    let pose = &poses[rep as usize];
                    buffer.clear();
                    ctx.contacts_of(rep as usize, pose, buffer);
                    let count = buffer.len() as u32;
                    if buffer.is_empty() {
                        return (count, None);
                    }
                    let centre_world = pose.transform_point(ctx.centroid_object);
                    let twist = solver.solve_with_slip_budget(buffer, centre_world, slip_budget_m);
                    (
                        count,
                        (!twist.is_zero()).then(|| twist.to_pose(centre_world)),
                    )
                },
            ));
        let motions = &self.motions;
        particles
            .par_iter_mut()
            .zip(contacts.par_iter_mut())
            .zip(self.groups.group_of().par_iter())
            .for_each(|((pose, count), &g)| {
                let (n, motion) = motions[g as usize];
                *count = n;
                if let Some(m) = motion {
                    *pose = m * *pose;
                }
            });
        Ok(())
    }
}
