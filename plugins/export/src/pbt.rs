//! Position / Bend / Twist text: one line per sample; for every present tape (in the
//! order left arm, right arm, left leg, right leg, back, head, left glove, right glove),
//! for every region along each of its chains (a glove's digits thumb first): the X, Y, Z
//! of the region's end (mm, internal frame: X forward, Y up, Z right), then its bend and
//! twist (degrees over the region). The time stamp in ms comes last.

use crate::text::{Delimiter, TextFile, DEGREES, MM};
use shapewrap::{BodyModel, BodyPart, BodyPose};
use std::io::{self, Write};

/// Which tapes, and which regions each contributes: per chain, each region the chain
/// runs over to its end, with the index of the chain's point at that end (a chain's
/// points end its pieces, and a bone may end inside a region).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PbtLayout {
    tapes: Vec<(BodyPart, Vec<Vec<RegionEnd>>)>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct RegionEnd {
    region: usize,
    point: usize,
}

impl PbtLayout {
    pub fn new(model: &BodyModel, parts: &[BodyPart]) -> Self {
        let tapes = BodyPart::ALL
            .iter()
            .filter(|p| parts.contains(p))
            .map(|part| {
                let layout = model.layout(*part);
                let n = layout.interval as usize;
                let chains = layout
                    .chains
                    .iter()
                    .map(|chain| {
                        let mut vertex = chain.start;
                        let mut ends = Vec::new();
                        for (k, piece) in chain.pieces(layout.interval).pieces.iter().enumerate() {
                            vertex += usize::from(piece.steps);
                            if vertex % n == 0 {
                                ends.push(RegionEnd {
                                    region: vertex / n - 1,
                                    point: k + 1,
                                });
                            }
                        }
                        ends
                    })
                    .collect();
                (*part, chains)
            })
            .collect();
        PbtLayout { tapes }
    }

    pub fn column_count(&self) -> usize {
        let regions: usize = self
            .tapes
            .iter()
            .flat_map(|(_, chains)| chains.iter().map(Vec::len))
            .sum();
        5 * regions + 1
    }
}

pub struct PbtWriter<W: Write> {
    layout: PbtLayout,
    file: TextFile<W>,
}

impl<W: Write> PbtWriter<W> {
    pub fn new(out: W, layout: PbtLayout, delimiter: Delimiter) -> Self {
        PbtWriter {
            layout,
            file: TextFile::new(out, delimiter),
        }
    }

    /// Appends one sample. A tape the pose lacks (disconnected) writes zeros, so that
    /// the columns stay where they are.
    pub fn write_pose(&mut self, pose: &BodyPose, time_ms: f64) -> io::Result<()> {
        let line = self.file.line();
        for (part, chains) in &self.layout.tapes {
            let shape = &pose.tapes[part.index()];
            let points = shape.chains();
            for (c, regions) in chains.iter().enumerate() {
                for at in regions {
                    let end = points.get(c).and_then(|points| points.get(at.point));
                    let angles = shape.angles.get(at.region);
                    match (end, angles) {
                        (Some(end), Some(a)) => {
                            line.push_vec3::<MM>((*end + shape.origin).to_array());
                            line.push::<DEGREES>(a.bend.to_degrees() as f64);
                            line.push::<DEGREES>(a.twist.to_degrees() as f64);
                        }
                        _ => {
                            line.push_vec3::<MM>([0.0; 3]);
                            line.push::<DEGREES>(0.0);
                            line.push::<DEGREES>(0.0);
                        }
                    }
                }
            }
        }
        self.file.end_line(time_ms)
    }

    pub fn flush(&mut self) -> io::Result<()> {
        self.file.flush()
    }

    pub fn into_inner(self) -> W {
        self.file.into_inner()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;
    use shapewrap::sim::{Motion, SimPerformer};
    use shapewrap::Subject;

    #[test]
    fn regions_positions_and_angles_in_order() {
        let performer = SimPerformer::new(Subject::default(), 1);
        let mut model = performer.homed_model();
        let sample = performer.all_region_angles(Motion::Walk, 0.3);
        let mut pose = BodyPose::homing(&model);
        model.solve(&std::array::from_fn(|i| Some(&sample[i][..])), &mut pose);
        let parts = [BodyPart::LeftLeg, BodyPart::LeftHand];
        let layout = PbtLayout::new(&model, &parts);
        // the simulated leg's first region is its lead, before the clamp: not on its chain
        assert_eq!(layout.column_count(), 5 * (15 + 15) + 1);
        let mut writer = PbtWriter::new(Vec::new(), layout.clone(), Delimiter::Comma);
        writer.write_pose(&pose, 300.0).unwrap();
        let text = String::from_utf8(writer.into_inner()).unwrap();
        let v: Vec<f32> = text
            .trim_end()
            .split(',')
            .map(|x| x.parse().unwrap())
            .collect();
        assert_eq!(v.len(), layout.column_count());
        // the left leg's fifth region on its chain (region 5, after the lead) ends where the
        // solved tape says, bending as read
        let leg = &pose.tapes[BodyPart::LeftLeg.index()];
        let end = leg.chains()[0][5] + leg.origin;
        assert!((Vec3::from_slice(&v[20..23]) - end).length() < 1e-3);
        assert!((v[23] - sample[BodyPart::LeftLeg.index()][5].bend.to_degrees()).abs() < 1e-4);
        assert_eq!(*v.last().unwrap(), 300.0);
    }
}
