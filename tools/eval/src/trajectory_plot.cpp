#include "vio/tools/eval/trajectory_plot.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace vio::tools {

namespace {

const cv::Scalar kWhite(255, 255, 255);
const cv::Scalar kBlack(0, 0, 0);
const cv::Scalar kGrid(225, 225, 225);
const cv::Scalar kGtColor(40, 40, 40);        // BGR: dark grey
const cv::Scalar kEstColor(30, 90, 230);      // BGR: orange-red
const cv::Scalar kErrColor(180, 100, 20);     // BGR: blue
constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;

// A "nice" tick step (1, 2 or 5 times a power of ten) giving about `target` intervals over `span`.
double nice_step(double span, int target) {
  if (!(span > 0.0)) {
    return 1.0;
  }
  const double raw = span / target;
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  const double f = raw / mag;
  return (f < 1.5 ? 1.0 : f < 3.5 ? 2.0 : f < 7.5 ? 5.0 : 10.0) * mag;
}

std::string tick_label(double v, double step) {
  const int decimals = std::clamp(static_cast<int>(std::ceil(-std::log10(step) + 1e-9)), 0, 6);
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, std::abs(v) < step * 1e-6 ? 0.0 : v);
  return buf;
}

void text(cv::Mat& img, const std::string& s, cv::Point org, double scale = 0.5, const cv::Scalar& color = kBlack,
          int thickness = 1) {
  cv::putText(img, s, org, kFont, scale, color, thickness, cv::LINE_AA);
}

cv::Size text_size(const std::string& s, double scale = 0.5, int thickness = 1) {
  int baseline = 0;
  return cv::getTextSize(s, kFont, scale, thickness, &baseline);
}

// Vertical axis label: drawn horizontally on a patch, rotated 90° counter-clockwise, pasted.
void vertical_text(cv::Mat& img, const std::string& s, cv::Point centre, double scale = 0.55) {
  const cv::Size sz = text_size(s, scale);
  cv::Mat patch(sz.height + 10, sz.width + 4, img.type(), kWhite);
  text(patch, s, cv::Point(2, sz.height + 3), scale);
  cv::Mat rotated;
  cv::rotate(patch, rotated, cv::ROTATE_90_COUNTERCLOCKWISE);
  const cv::Rect roi(centre.x - rotated.cols / 2, centre.y - rotated.rows / 2, rotated.cols, rotated.rows);
  const cv::Rect inside = roi & cv::Rect(0, 0, img.cols, img.rows);
  if (inside.area() == roi.area()) {
    rotated.copyTo(img(roi));
  }
}

// Maps data coordinates to a pixel rectangle; y grows upwards in data, downwards in pixels.
struct Axes {
  cv::Rect area;
  double x0, x1, y0, y1;
  cv::Point2d px(double x, double y) const {
    return {area.x + (x - x0) / (x1 - x0) * area.width, area.y + area.height - (y - y0) / (y1 - y0) * area.height};
  }
};

// Grid, frame, ticks and their labels.
void draw_axes(cv::Mat& img, const Axes& a, const std::string& x_label, const std::string& y_label) {
  const double sx = nice_step(a.x1 - a.x0, 8);
  const double sy = nice_step(a.y1 - a.y0, 6);
  for (double x = std::ceil(a.x0 / sx) * sx; x <= a.x1 + 1e-9 * sx; x += sx) {
    const int u = static_cast<int>(std::lround(a.px(x, a.y0).x));
    cv::line(img, {u, a.area.y}, {u, a.area.y + a.area.height}, kGrid, 1);
    cv::line(img, {u, a.area.y + a.area.height}, {u, a.area.y + a.area.height + 5}, kBlack, 1);
    const std::string l = tick_label(x, sx);
    text(img, l, {u - text_size(l, 0.45).width / 2, a.area.y + a.area.height + 22}, 0.45);
  }
  for (double y = std::ceil(a.y0 / sy) * sy; y <= a.y1 + 1e-9 * sy; y += sy) {
    const int v = static_cast<int>(std::lround(a.px(a.x0, y).y));
    cv::line(img, {a.area.x, v}, {a.area.x + a.area.width, v}, kGrid, 1);
    cv::line(img, {a.area.x - 5, v}, {a.area.x, v}, kBlack, 1);
    const std::string l = tick_label(y, sy);
    const cv::Size s = text_size(l, 0.45);
    text(img, l, {a.area.x - 9 - s.width, v + s.height / 2}, 0.45);
  }
  cv::rectangle(img, a.area, kBlack, 1);
  const cv::Size xs = text_size(x_label, 0.55);
  text(img, x_label, {a.area.x + a.area.width / 2 - xs.width / 2, a.area.y + a.area.height + 48}, 0.55);
  vertical_text(img, y_label, {a.area.x - 68, a.area.y + a.area.height / 2});
}

void polyline(cv::Mat& img, const Axes& a, const std::vector<cv::Point2d>& data, const cv::Scalar& color, int thickness) {
  std::vector<cv::Point> pts;
  pts.reserve(data.size());
  for (const cv::Point2d& d : data) {
    const cv::Point2d p = a.px(d.x, d.y);
    pts.emplace_back(static_cast<int>(std::lround(p.x)), static_cast<int>(std::lround(p.y)));
  }
  if (pts.size() >= 2) {
    cv::polylines(img, pts, false, color, thickness, cv::LINE_AA);
  }
}

void legend(cv::Mat& img, cv::Point top_right, const std::vector<std::pair<std::string, cv::Scalar>>& entries) {
  int width = 0;
  for (const auto& e : entries) {
    width = std::max(width, text_size(e.first, 0.5).width);
  }
  const int row = 22;
  const cv::Rect box(top_right.x - width - 56, top_right.y, width + 48, row * static_cast<int>(entries.size()) + 10);
  cv::rectangle(img, box, kWhite, cv::FILLED);
  cv::rectangle(img, box, kBlack, 1);
  for (std::size_t k = 0; k < entries.size(); ++k) {
    const int y = box.y + 16 + row * static_cast<int>(k);
    if (entries[k].first == "start") {
      cv::circle(img, {box.x + 20, y - 4}, 5, entries[k].second, 2, cv::LINE_AA);
    } else {
      cv::line(img, {box.x + 8, y - 4}, {box.x + 32, y - 4}, entries[k].second, 2, cv::LINE_AA);
    }
    text(img, entries[k].first, {box.x + 40, y + 1}, 0.5);
  }
}

}  // namespace

void write_trajectory_plot(const std::string& png_path, const EvalResult& r) {
  constexpr int kWidth = 1000;
  constexpr int kTopHeight = 760;
  constexpr int kBottomHeight = 340;
  cv::Mat img(kTopHeight + kBottomHeight, kWidth, CV_8UC3, kWhite);

  // --- top view -----------------------------------------------------------------------------
  const core::Trajectory aligned = core::apply_alignment(r.matched.est, r.T_gt_est);
  std::vector<cv::Point2d> gt_xy;
  std::vector<cv::Point2d> est_xy;
  double xmin = std::numeric_limits<double>::infinity();
  double xmax = -xmin;
  double ymin = xmin;
  double ymax = -xmin;
  const auto extend = [&](const Eigen::Vector3d& p) {
    xmin = std::min(xmin, p.x());
    xmax = std::max(xmax, p.x());
    ymin = std::min(ymin, p.y());
    ymax = std::max(ymax, p.y());
  };
  // Top view: x-y for gravity-aligned worlds (w: gravity along -z). KITTI poses live in the first
  // camera frame (y down, z forward), whose top view is x-z.
  const bool camera_frame = !r.matched.gt.has_timestamps;
  const Eigen::Index vertical_axis = camera_frame ? 2 : 1;
  const auto plane = [&](const Eigen::Vector3d& p) { return Eigen::Vector3d(p.x(), p(vertical_axis), 0.0); };
  for (const core::StampedPose& p : r.matched.gt.poses) {
    const Eigen::Vector3d q = plane(p.position_m);
    gt_xy.emplace_back(q.x(), q.y());
    extend(q);
  }
  for (const core::StampedPose& p : aligned.poses) {
    const Eigen::Vector3d q = plane(p.position_m);
    est_xy.emplace_back(q.x(), q.y());
    extend(q);
  }
  const cv::Rect top_area(100, 60, kWidth - 100 - 30, kTopHeight - 60 - 70);
  // Equal metres per pixel on both axes: widen the smaller span around its centre.
  double span = std::max({xmax - xmin, (ymax - ymin) * top_area.width / top_area.height, 1e-3});
  span *= 1.08;
  const double cx = 0.5 * (xmin + xmax);
  const double cy = 0.5 * (ymin + ymax);
  const double span_y = span * top_area.height / top_area.width;
  const Axes top{top_area, cx - span / 2, cx + span / 2, cy - span_y / 2, cy + span_y / 2};
  draw_axes(img, top, "x [m]", camera_frame ? "z [m]" : "y [m]");
  polyline(img, top, gt_xy, kGtColor, 2);
  polyline(img, top, est_xy, kEstColor, 2);
  if (!gt_xy.empty()) {
    const cv::Point2d s = top.px(gt_xy.front().x, gt_xy.front().y);
    cv::circle(img, {static_cast<int>(std::lround(s.x)), static_cast<int>(std::lround(s.y))}, 5, kBlack, 2, cv::LINE_AA);
  }
  char scale_buf[48] = "";
  if (r.alignment == core::AlignmentType::kSim3) {
    std::snprintf(scale_buf, sizeof scale_buf, " (scale %.4f)", r.T_gt_est.scale);
  }
  const std::string scale_text = scale_buf;
  char title[256];
  std::snprintf(title, sizeof title, "Top view (%s), %s alignment%s: ATE rmse %.4f m over %.2f m, %zu poses",
                camera_frame ? "x-z" : "x-y", std::string(core::to_string(r.alignment)).c_str(),
                scale_text.c_str(),
                r.ate.translation.rmse, r.length_m, r.matched.size());
  text(img, title, {top_area.x, 35}, 0.55, kBlack, 1);
  legend(img, {top_area.x + top_area.width - 8, top_area.y + 8},
         {{"ground truth", kGtColor}, {"estimate (aligned)", kEstColor}, {"start", kBlack}});

  // --- translation error over time -------------------------------------------------------------
  const bool stamped = r.matched.gt.has_timestamps;
  const double t0 = r.matched.gt.poses.empty() ? 0.0 : r.matched.gt.poses.front().t_s();
  std::vector<cv::Point2d> err;
  double tmax = 0.0;
  double emax = 0.0;
  for (std::size_t k = 0; k < r.matched.size(); ++k) {
    const double x = stamped ? r.matched.gt.poses[k].t_s() - t0 : static_cast<double>(k);
    err.emplace_back(x, r.ate.translation_m[k]);
    tmax = std::max(tmax, x);
    emax = std::max(emax, r.ate.translation_m[k]);
  }
  const cv::Rect bottom_area(100, kTopHeight + 40, kWidth - 100 - 30, kBottomHeight - 40 - 70);
  const Axes bottom{bottom_area, 0.0, std::max(tmax, 1e-6), 0.0, std::max(emax * 1.1, 1e-6)};
  draw_axes(img, bottom, stamped ? "time since first match [s]" : "pose index", "error [m]");
  polyline(img, bottom, err, kErrColor, 1);
  const int rmse_v = static_cast<int>(std::lround(bottom.px(0.0, r.ate.translation.rmse).y));
  for (int u = bottom_area.x; u < bottom_area.x + bottom_area.width; u += 12) {
    cv::line(img, {u, rmse_v}, {std::min(u + 6, bottom_area.x + bottom_area.width), rmse_v}, kEstColor, 1);
  }
  text(img, "ATE translation error |p_gt - T_gt_est p_est| over time", {bottom_area.x, kTopHeight + 25}, 0.55);
  legend(img, {bottom_area.x + bottom_area.width - 8, bottom_area.y + 8},
         {{"error", kErrColor}, {"rmse " + tick_label(r.ate.translation.rmse, 1e-4) + " m", kEstColor}});

  bool ok = false;
  try {
    ok = cv::imwrite(png_path, img);
  } catch (const cv::Exception& e) {
    throw std::runtime_error(png_path + ": cannot write the plot: " + e.what());
  }
  if (!ok) {
    throw std::runtime_error(png_path + ": cannot write the plot (check the directory and the .png extension)");
  }
}

}  // namespace vio::tools
