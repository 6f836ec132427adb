#include "helix_rod/ros/display.h"

#include <nav_msgs/Path.h>
#include <visualization_msgs/MarkerArray.h>

#include "helix_rod/ros/conversions.h"

namespace helix_rod {

Display::Display(ros::NodeHandle& nh, const std::string& name, const core::NodeParameters& p) : name_(name), p_(p) {
  // A newcomer gets the latched message; if the latest outcome was not drawn yet (nobody watched), draw it now.
  const ros::SubscriberStatusCallback connected = [this](const ros::SingleSubscriberPublisher&) { request(true); };
  path_pub_ = nh.advertise<nav_msgs::Path>("centerline", 1, connected, ros::SubscriberStatusCallback(),
                                           ros::VoidConstPtr(), true);
  marker_pub_ = nh.advertise<visualization_msgs::MarkerArray>("markers", 1, connected, ros::SubscriberStatusCallback(),
                                                              ros::VoidConstPtr(), true);
  // One-shot, armed by request() for a held-back outcome.
  timer_ = nh.createWallTimer(ros::WallDuration(1.0), &Display::timer, this, true, false);
}

Display::~Display() { stop(); }

void Display::stop() {
  std::lock_guard<std::mutex> tl(timer_mutex_);
  timer_.stop();
}

void Display::configure(const core::NodeParameters& p, bool redraw) {
  std::lock_guard<std::mutex> lock(mutex_);
  p_ = p;
  if (redraw && have_) path_stale_ = markers_stale_ = true;
}

void Display::show(core::FollowOutcome&& o, const RodConfiguration::ConstPtr& config, const std_msgs::Header& header) {
  std::lock_guard<std::mutex> lock(mutex_);
  have_ = true;
  if (o.helix)
    branch_ = std::move(o.branch);
  shape_ = std::move(o.shape);  // null for a helix: made from branch_ when it is drawn
  ghosts_ = std::move(o.ghosts);
  label_at_ = o.tip.position;
  config_ = config;
  header_ = header;
  path_stale_ = markers_stale_ = true;
}

void Display::relabel(const RodConfiguration::ConstPtr& config) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!have_) return;
  config_ = config;
  markers_stale_ = true;
}

bool Display::take(bool forced, Frame* f, double* wait) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!have_) return false;
  f->path = path_stale_ && path_pub_.getNumSubscribers() > 0;
  f->markers = markers_stale_ && marker_pub_.getNumSubscribers() > 0;
  if (!f->path && !f->markers) return false;  // nobody watches: nothing is built (a newcomer's connect draws)
  if (!forced && p_.display_rate > 0.0) {
    // At most display_rate draws a second; a held-back outcome is drawn when the period is over.
    const double period = 1.0 / p_.display_rate;
    const double since = (ros::WallTime::now() - last_draw_).toSec();
    if (since < period - 5e-4) {
      if (!armed_) {
        armed_ = true;
        *wait = period - since;
      }
      return false;
    }
  }
  if (!shape_) shape_ = std::make_shared<core::HelixShape>(branch_);
  f->shape = shape_;
  f->header = header_;
  f->p = p_;
  f->label = config_ ? labelText(*config_) : std::string();
  f->label_at = label_at_;
  if (f->markers && p_.publish_branches) f->ghosts = ghosts_;
  if (f->path) path_stale_ = false;
  if (f->markers) markers_stale_ = false;
  last_draw_ = ros::WallTime::now();
  return true;
}

void Display::request(bool forced) {
  double wait = 0.0;
  {
    std::lock_guard<std::mutex> dl(draw_mutex_);
    Frame f;
    if (take(forced, &f, &wait)) draw(f);
  }
  if (wait > 0.0) {
    // A one-shot timer for the held-back outcome (re-armed outside the locks its callback takes).
    std::lock_guard<std::mutex> tl(timer_mutex_);
    timer_.stop();
    timer_.setPeriod(ros::WallDuration(wait));
    timer_.start();
  }
}

void Display::draw(const Frame& f) {
  if (f.path) {
    const nav_msgs::Path::Ptr path = boost::make_shared<nav_msgs::Path>();
    if (f.p.publish_centerline) {
      f.shape->sample(core::pathSamples(*f.shape, core::sceneOptions(f.p, f.p.rod.diameter)), &buffers_.samples);
      toPathMsg(buffers_.samples, f.header, path.get());
    } else {
      path->header = f.header;  // switched off live: an empty path, so that a latched old one does not stay
    }
    path_pub_.publish(path);
  }
  if (f.markers) {
    const visualization_msgs::MarkerArray::Ptr arr = boost::make_shared<visualization_msgs::MarkerArray>();
    addRodMarkers(*f.shape, f.p, f.header, f.label, f.label_at, name_, &buffers_, arr.get());
    addGhostMarkers(f.ghosts, f.p, f.header, arr.get());
    marker_pub_.publish(arr);
  }
}

void Display::timer(const ros::WallTimerEvent&) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    armed_ = false;
  }
  request(false);
}

}  // namespace helix_rod
