// Procedural meshes (plane, box, sphere, cylinder), the tessellated Newell teapot and a PLY loader.
// Every generator returns an object-space Mesh with per-vertex normals and uvs.
#pragma once

#include <string>

#include "pixtrace/scene/scene.h"

namespace pixtrace {

/// A plane in the object's XZ plane (y = 0, normal +y), centred at the origin, sizeX by sizeZ,
/// split into divisions x divisions quads; uv runs over [0, uvScale] along x and z.
Mesh makePlane(float sizeX, float sizeZ, int divisions = 1, float uvScale = 1);

/// An axis-aligned box centred at the origin with the given half extents; each face has
/// its own vertices (flat normals) and a [0,1]^2 uv square.
Mesh makeBox(Vec3 halfExtents);

/// A latitude-longitude sphere of `rings` latitude bands and `segments` longitude slices
/// (2 * segments * (rings - 1) triangles); u follows longitude, v latitude.
Mesh makeUvSphere(float radius, int rings, int segments);

/// A cylinder along y from -height/2 to height/2; with caps it is closed, without it is a tube.
Mesh makeCylinder(float radius, float height, int segments, bool capped = true);

/// The smallest uv sphere with at least `triangles` triangles (for the complexity sweep).
Mesh makeSphereWithTriangles(float radius, long triangles);

/// Which axis of a mesh file points up (pixtrace is Y-up).
enum class UpAxis { Y, Z };

/// Tessellates bicubic Bezier patches in Newell's text format ("teapot" file) into
/// `steps` x `steps` quads per patch; a Z-up file (the teapot's convention, the default) is
/// rotated to pixtrace's Y-up. Throws Error naming the file if it cannot be read or is malformed.
Mesh loadBezierPatches(const std::string& path, int steps, UpAxis up = UpAxis::Z);

/// Loads a Wavefront .obj file (tinyobjloader) as one triangulated mesh, Y-up as the format
/// is by convention; the first material's groups are not kept. Throws Error naming the file.
Mesh loadObj(const std::string& path);

/// The Newell teapot from data/meshes/newell-teapot/teapot (see data/README.md).
Mesh makeTeapot(int steps = 8);

/// Loads a triangle (or polygon, fan-triangulated) PLY mesh, ASCII or binary little-endian;
/// only x, y, z (and nx, ny, nz, u/s, v/t when present) are used. Throws Error naming the file.
Mesh loadPly(const std::string& path);

/// Directory holding pixtrace's run-time data (data/ of the source tree, see data/README.md).
std::string dataDirectory();

/// Fills in area-weighted vertex normals when the mesh has none (or not one per vertex).
void computeVertexNormals(Mesh& mesh);

/// Axis-aligned bounds of a mesh's positions: {min, max}.
std::pair<Vec3, Vec3> meshBounds(const Mesh& mesh);

}  // namespace pixtrace
