// Template definitions for scene.h.
#pragma once

namespace pixtrace {

namespace detail {
inline float lerpValue(float a, float b, float t) { return a + (b - a) * t; }
inline Vec3 lerpValue(Vec3 a, Vec3 b, float t) { return lerp(a, b, t); }
}  // namespace detail

template <typename T>
T Track<T>::at(float t, T fallback) const {
  if (keys.empty()) return fallback;
  if (t <= keys.front().first) return keys.front().second;
  if (t >= keys.back().first) return keys.back().second;
  for (size_t i = 1; i < keys.size(); ++i) {
    if (t <= keys[i].first) {
      const auto& [t0, v0] = keys[i - 1];
      const auto& [t1, v1] = keys[i];
      float span = t1 - t0;
      return span > 0 ? detail::lerpValue(v0, v1, (t - t0) / span) : v1;
    }
  }
  return keys.back().second;
}

}  // namespace pixtrace
