// Real-image textures in vio-sim: an image file becomes a texture with its content (not a procedural
// pattern), the scene uses it for the first textures, and a bad file or config value is an error
// naming it.
#include <gtest/gtest.h>

#include <filesystem>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <stdexcept>
#include <string>

#include "vio/tools/sim/procedural_texture.hpp"
#include "vio/tools/sim/scene.hpp"
#include "vio/tools/sim/simulation_config.hpp"

namespace vio::tools {
namespace {

namespace fs = std::filesystem;

// Left half dark (20), right half bright (230), a 256 x 128 image: resampling must keep both halves.
fs::path write_half_image() {
  const fs::path p = fs::temp_directory_path() / "vio_sim_texture_half.png";
  cv::Mat img(128, 256, CV_8UC1, cv::Scalar(20));
  img(cv::Rect(128, 0, 128, 128)).setTo(cv::Scalar(230));
  EXPECT_TRUE(cv::imwrite(p.string(), img));
  return p;
}

TEST(SimTexture, ImageBecomesTextureWithItsContent) {
  const fs::path p = write_half_image();
  const MipTexture t = load_image_texture(p.string(), 6);  // 64 x 64
  ASSERT_EQ(t.size(0), 64);
  const float dark = 0.02f + 0.96f * 20.0f / 255.0f;
  const float bright = 0.02f + 0.96f * 230.0f / 255.0f;
  EXPECT_NEAR(t.texel(0, 5, 10), dark, 1e-3);
  EXPECT_NEAR(t.texel(0, 58, 50), bright, 1e-3);
  fs::remove(p);
}

TEST(SimTexture, SceneUsesImagesForTheFirstTextures) {
  const fs::path p = write_half_image();
  SceneLayout layout;
  layout.texture_images = {p.string()};
  const Scene with = build_scene({Eigen::Vector3d::Zero(), Eigen::Vector3d(2.0, 0.0, 0.0)}, layout, 7, 3, 6);
  const Scene without = build_scene({Eigen::Vector3d::Zero(), Eigen::Vector3d(2.0, 0.0, 0.0)}, SceneLayout{}, 7, 3, 6);
  ASSERT_EQ(with.textures.size(), 3U);
  const MipTexture direct = load_image_texture(p.string(), 6);
  for (int y = 0; y < 64; y += 7) {
    for (int x = 0; x < 64; x += 7) EXPECT_EQ(with.textures[0].texel(0, x, y), direct.texel(0, x, y));
  }
  // The other textures stay the procedural ones of the same seed.
  EXPECT_EQ(with.textures[1].texel(0, 9, 9), without.textures[1].texel(0, 9, 9));
  fs::remove(p);
}

TEST(SimTexture, BadImageOrConfigValueIsAnErrorNamingIt) {
  try {
    load_image_texture("no/such/texture.png", 6);
    FAIL() << "a missing image was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("texture image 'no/such/texture.png'"), std::string::npos) << e.what();
  }
  SimulationConfig c = default_simulation_config();
  apply_config_text("scene: {texture_images: [a.png, b.png]}\n", "sim.yaml", c);
  ASSERT_TRUE(c.layout);
  ASSERT_EQ(c.layout->texture_images.size(), 2U);
  EXPECT_EQ(c.layout->texture_images[1], "b.png");
  try {
    apply_config_text("scene: {texture_images: a.png}\n", "sim.yaml", c);
    FAIL() << "a scalar was accepted as a list";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("'scene.texture_images': expected a list of image file names"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace vio::tools
