// Pictures a person compares with the paper: handspace maps (Figs. 2B/2C, 3A/3B, 4B) and the
// workspace with the limb (Figs. 3C/4C, and the frames of a trial video). OpenCV, headless.
#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "limbwave/gcm.hpp"
#include "limbwave/scenario.hpp"

namespace limbwave::sim {

/// Colours (BGR) shared by every picture.
namespace colour {
inline const cv::Scalar target{60, 200, 60};     ///< effective target / target ball: green
inline const cv::Scalar obstacle{50, 50, 230};   ///< effective obstacle: red
inline const cv::Scalar ball{180, 120, 255};     ///< balls in the workspace: pink
inline const cv::Scalar bar{200, 120, 40};       ///< obstacles in the workspace: blue
inline const cv::Scalar limb{30, 30, 30};
inline const cv::Scalar path{255, 0, 200};       ///< planned path: magenta
inline const cv::Scalar start{255, 80, 0};       ///< start of the limb: blue
inline const cv::Scalar rigid{230, 140, 20};     ///< the rigid wrist's (H2) path next to H3's: blue
inline const cv::Scalar closed{70, 70, 70};      ///< outside the handspace
}  // namespace colour

/// One α-level of the final GCM: G colour-coded blue (early) → red (late), effective targets green,
/// effective obstacles red, unreached white, closed cells grey; x right, z up; `scale` px per cell.
cv::Mat render_gcm_slice(const Lattice& lat, const GcmData& ws, int level, int scale);
/// One α-level of the wave at one instant: u colour-coded, the extended image (cls != 0) black.
cv::Mat render_wave_slice(const Lattice& lat, const float* u, const std::vector<uint8_t>& ext_cls, int level,
                          int scale);
/// One α-level of an extended image alone: free white, occupied black (target-class dark green).
cv::Mat render_image_slice(const Lattice& lat, const std::vector<uint8_t>& ext_cls, int level, int scale);
/// Draws the handspace path (x_h only) onto a slice picture; start marked.
void draw_path(cv::Mat& img, const Lattice& lat, const Trajectory& tr, int scale);
/// An oblique 3-D view of Ω in H3 (targets green, obstacles red), the plane α = α* in yellow, the
/// start in blue and the path in magenta — the counterpart of the paper's Fig. 4B.
/// `rigid` (optional): a path of the rigid wrist, drawn in blue in the α* plane (Fig. 4C's path that
/// "goes closely to the target").
cv::Mat render_oblique(const Lattice& lat, const GcmData& ws, const Trajectory* tr, double alpha_star,
                       const Trajectory* rigid = nullptr);
/// Tiles pictures into a grid with captions.
cv::Mat montage(const std::vector<cv::Mat>& imgs, const std::vector<std::string>& captions, int cols);

/// The workspace at time t: ground, obstacles, balls, and the limb at q (drawn solid), plus
/// `ghosts` (earlier limb poses, faint) and an optional hand-tip path (m, world coordinates).
struct WorkspaceView {
  double px_per_m = 400;
  Vec2 lo{-0.8, -0.8}, hi{0.9, 1.0};  ///< visible region, m
};
/// `second_tip_path` and `second_q` (optional): another limb's hand-tip path and final pose, in blue
/// (the rigid wrist next to the bending one).
cv::Mat render_workspace(const Scenario& s, const std::vector<ObjectState>& objects, const JointVec& q,
                         const std::vector<JointVec>& ghosts, const std::vector<Vec2>& tip_path,
                         const WorkspaceView& view, const std::string& caption,
                         const std::vector<Vec2>& second_tip_path = {}, const JointVec* second_q = nullptr);
/// Pixel of a world point in a workspace picture.
cv::Point to_pixel(const WorkspaceView& v, const Vec2& p);

}  // namespace limbwave::sim
