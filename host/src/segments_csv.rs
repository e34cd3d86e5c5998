//! `segments.csv`: one row per frame and segment — time, orientation, angular velocity and
//! acceleration, in SI units (orientation as a segment-to-world quaternion w, x, y, z).

use std::io::Write;
use stride_core::body::Segment;
use stride_core::protocol::SegmentFrame;

pub const HEADER: &str =
    "time_s,segment,qw,qx,qy,qz,wx_rad_s,wy_rad_s,wz_rad_s,ax_m_s2,ay_m_s2,az_m_s2";

pub fn write(out: &mut impl Write, frames: &[SegmentFrame]) -> std::io::Result<()> {
    writeln!(out, "{HEADER}")?;
    for f in frames {
        let t = f.t.micros as f64 * 1e-6;
        for seg in Segment::ALL {
            let s = &f.segments[seg.index()];
            let q = s.orientation.q;
            let w = s.angular_velocity.v;
            let a = s.acceleration.v;
            writeln!(
                out,
                "{t:.6},{},{:.6},{:.6},{:.6},{:.6},{:.4},{:.4},{:.4},{:.3},{:.3},{:.3}",
                seg.name(),
                q.w,
                q.x,
                q.y,
                q.z,
                w.x,
                w.y,
                w.z,
                a.x,
                a.y,
                a.z
            )?;
        }
    }
    Ok(())
}
