#pragma once
// Which file a camera's configured device name opens. udev names every V4L2 node twice under
// /dev/v4l/: by-id (bus + vendor + model + serial, e.g. "usb-Arducam_OV9281_USB_Camera_UC621-
// video-index0") stays the same whichever port or order the camera enumerates in, which a
// /dev/videoN number does not. Reopening by name after an unplug follows the symlink to the new
// node.
#include <string>

namespace vio::drivers {

// A name with a '/' is a path and is used as given ("/dev/video0", "./video0",
// "/dev/v4l/by-path/..."); "videoN" is /dev/videoN; any other bare name is looked up in
// /dev/v4l/by-id/. Throws std::invalid_argument for an empty name, "." or "..".
[[nodiscard]] std::string resolve_v4l2_device_path(const std::string& name);

}  // namespace vio::drivers
