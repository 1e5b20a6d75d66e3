// A small independent reader of the .glb files the exporter writes, for the tests: the
// JSON, float accessors, and the pose of every vertex at an animation key (nodes' TRS and
// morph weights taken from the channels at that key, so no interpolation is involved).
#pragma once

#include <Eigen/Dense>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <vector>

namespace m4face::test {

struct Glb {
  nlohmann::json doc;
  std::vector<uint8_t> bin;

  static Glb read(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    std::vector<uint8_t> all((std::istreambuf_iterator<char>(in)),
                             std::istreambuf_iterator<char>());
    auto u32 = [&](size_t at) {
      if (at + 4 > all.size()) throw std::runtime_error("truncated");
      uint32_t v;
      std::memcpy(&v, &all[at], 4);
      return v;
    };
    if (u32(0) != 0x46546C67 || u32(4) != 2 || u32(8) != all.size())
      throw std::runtime_error("bad header");
    const uint32_t jl = u32(12);
    if (u32(16) != 0x4E4F534A) throw std::runtime_error("no JSON chunk");
    Glb g;
    g.doc = nlohmann::json::parse(all.begin() + 20, all.begin() + 20 + jl);
    const size_t b = 20 + jl;
    const uint32_t bl = u32(b);
    if (u32(b + 4) != 0x004E4942) throw std::runtime_error("no BIN chunk");
    g.bin.assign(all.begin() + static_cast<long>(b + 8),
                 all.begin() + static_cast<long>(b + 8 + bl));
    return g;
  }

  std::vector<float> floats(int accessor) const {
    const auto& a = doc["accessors"][static_cast<size_t>(accessor)];
    if (a["componentType"] != 5126) throw std::runtime_error("not a float accessor");
    static const std::map<std::string, size_t> comps = {
        {"SCALAR", 1}, {"VEC2", 2}, {"VEC3", 3}, {"VEC4", 4}};
    const size_t per = comps.at(a["type"].get<std::string>());
    const size_t n = a["count"].get<size_t>() * per;
    std::vector<float> out(n, 0.0f);  // no bufferView: zeros (glTF 2.0 accessors)
    if (a.contains("bufferView")) {
      const auto& v = doc["bufferViews"][a["bufferView"].get<size_t>()];
      const size_t off = v.value("byteOffset", size_t{0}) + a.value("byteOffset", size_t{0});
      std::memcpy(out.data(), &bin.at(off), n * 4);
    }
    if (a.contains("sparse")) {  // the listed elements substituted (unsigned int indices)
      const auto& sp = a["sparse"];
      const size_t count = sp["count"].get<size_t>();
      if (sp["indices"]["componentType"] != 5125) throw std::runtime_error("sparse indices");
      auto at = [&](const nlohmann::json& ref) {
        const auto& v = doc["bufferViews"][ref["bufferView"].get<size_t>()];
        return v.value("byteOffset", size_t{0}) + ref.value("byteOffset", size_t{0});
      };
      std::vector<uint32_t> idx(count);
      std::memcpy(idx.data(), &bin.at(at(sp["indices"])), count * 4);
      for (size_t i = 0; i < count; ++i) {
        if (idx[i] * per + per > n) throw std::runtime_error("sparse index out of range");
        std::memcpy(&out[idx[i] * per], &bin.at(at(sp["values"]) + i * per * 4), per * 4);
      }
    }
    return out;
  }

  // Key times of the first animation's first sampler.
  std::vector<float> keys() const {
    return floats(doc["animations"][0]["samplers"][0]["input"].get<int>());
  }

  // World positions of every primitive's vertices at key `k`, by material index (the
  // exporter gives part p material p): material -> #V by 3.
  std::map<int, std::vector<double>> pose(size_t k) const {
    const auto& nodes = doc["nodes"];
    std::vector<Eigen::Vector3d> t(nodes.size(), Eigen::Vector3d::Zero()),
        s(nodes.size(), Eigen::Vector3d::Ones());
    std::vector<Eigen::Quaterniond> r(nodes.size(), Eigen::Quaterniond::Identity());
    std::map<size_t, std::vector<float>> weights;
    for (size_t i = 0; i < nodes.size(); ++i) {
      const auto& n = nodes[i];
      auto vec = [](const nlohmann::json& a) {
        return Eigen::Vector3d(a[0].get<double>(), a[1].get<double>(), a[2].get<double>());
      };
      if (n.contains("translation")) t[i] = vec(n["translation"]);
      if (n.contains("scale")) s[i] = vec(n["scale"]);
      if (n.contains("rotation"))
        r[i] = Eigen::Quaterniond(n["rotation"][3].get<double>(), n["rotation"][0].get<double>(),
                                  n["rotation"][1].get<double>(), n["rotation"][2].get<double>());
      if (n.contains("mesh") && doc["meshes"][n["mesh"].get<size_t>()].contains("weights"))
        weights[i] = doc["meshes"][n["mesh"].get<size_t>()]["weights"].get<std::vector<float>>();
    }
    if (doc.contains("animations")) {
      const auto& an = doc["animations"][0];
      for (const auto& c : an["channels"]) {
        const size_t node = c["target"]["node"];
        const std::string path = c["target"]["path"];
        const auto& smp = an["samplers"][c["sampler"].get<size_t>()];
        const std::vector<float> out = floats(smp["output"]);
        const size_t nk = floats(smp["input"]).size();
        const size_t per = out.size() / nk;
        const float* v = &out[k * per];
        if (path == "translation") t[node] = Eigen::Vector3d(v[0], v[1], v[2]);
        if (path == "rotation") r[node] = Eigen::Quaterniond(v[3], v[0], v[1], v[2]).normalized();
        if (path == "weights") weights[node].assign(v, v + per);
      }
    }
    std::vector<int> parent(nodes.size(), -1);
    for (size_t i = 0; i < nodes.size(); ++i)
      if (nodes[i].contains("children"))
        for (int c : nodes[i]["children"]) parent[static_cast<size_t>(c)] = static_cast<int>(i);
    auto world = [&](size_t i) {
      Eigen::Affine3d m = Eigen::Affine3d::Identity();
      for (int j = static_cast<int>(i); j >= 0; j = parent[static_cast<size_t>(j)]) {
        const auto u = static_cast<size_t>(j);
        Eigen::Affine3d l = Eigen::Translation3d(t[u]) * r[u] * Eigen::Scaling(s[u]);
        m = l * m;
      }
      return m;
    };
    std::map<int, std::vector<double>> out;
    for (size_t i = 0; i < nodes.size(); ++i) {
      if (!nodes[i].contains("mesh")) continue;
      const Eigen::Affine3d m = world(i);
      for (const auto& prim : doc["meshes"][nodes[i]["mesh"].get<size_t>()]["primitives"]) {
        std::vector<float> p = floats(prim["attributes"]["POSITION"]);
        if (prim.contains("targets")) {
          const std::vector<float>& w = weights[i];
          for (size_t j = 0; j < prim["targets"].size(); ++j) {
            const std::vector<float> d = floats(prim["targets"][j]["POSITION"]);
            for (size_t q = 0; q < p.size(); ++q) p[q] += w[j] * d[q];
          }
        }
        std::vector<double>& o = out[prim["material"].get<int>()];
        for (size_t q = 0; q + 2 < p.size(); q += 3) {
          const Eigen::Vector3d x = m * Eigen::Vector3d(p[q], p[q + 1], p[q + 2]);
          o.push_back(x.x());
          o.push_back(x.y());
          o.push_back(x.z());
        }
      }
    }
    return out;
  }
};

}  // namespace m4face::test
