#include "io/xdmf.h"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <stdexcept>

#include "io/hdf5_file.h"

namespace io {
namespace {

std::string escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&apos;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

// A DataItem of doubles stored in the .h5 at `dataset`, shape "points" or "points 3".
std::string data_item(const std::string& h5, const std::string& dataset, std::size_t points,
                      bool vector) {
  const std::string dims = std::to_string(points) + (vector ? " 3" : "");
  return "<DataItem Dimensions=\"" + dims +
         "\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">" + escape(h5) + ":" +
         escape(dataset) + "</DataItem>";
}

std::string attribute(const std::string& name, const std::string& item, bool vector) {
  return "        <Attribute Name=\"" + name + "\" AttributeType=\"" +
         (vector ? "Vector" : "Scalar") + "\" Center=\"Node\">\n          " + item +
         "\n        </Attribute>\n";
}

}  // namespace

std::string xdmf_text(const std::string& h5_name, const std::vector<XdmfFrame>& frames,
                      const std::string& radius_dataset) {
  std::string x =
      "<?xml version=\"1.0\" ?>\n"
      "<!DOCTYPE Xdmf SYSTEM \"Xdmf.dtd\" []>\n"
      "<Xdmf Version=\"3.0\">\n"
      "  <Domain>\n"
      "    <Grid Name=\"particles\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
  for (const XdmfFrame& f : frames) {
    char time[32];
    std::snprintf(time, sizeof time, "%.17g", f.time);
    const std::string n = std::to_string(f.points);
    const std::string name = std::filesystem::path(f.group).filename().string();
    x += "      <Grid Name=\"" + escape(name) + "\" GridType=\"Uniform\">\n";
    x += "        <Time Value=\"" + std::string(time) + "\"/>\n";
    x += "        <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" + n + "\"/>\n";
    x += "        <Geometry GeometryType=\"XYZ\">\n          " +
         data_item(h5_name, f.group + "/position_m", f.points, true) + "\n        </Geometry>\n";
    x += attribute("velocity", data_item(h5_name, f.group + "/velocity_m_s", f.points, true), true);
    x += attribute("damage", data_item(h5_name, f.group + "/damage", f.points, false), false);
    x += attribute("radius", data_item(h5_name, radius_dataset, f.points, false), false);
    x += "      </Grid>\n";
  }
  x += "    </Grid>\n  </Domain>\n</Xdmf>\n";
  return x;
}

void write_xdmf(const std::string& xmf_path, const std::string& h5_name,
                const std::vector<XdmfFrame>& frames, const std::string& radius_dataset) {
  const std::string text = xdmf_text(h5_name, frames, radius_dataset);
  write_atomically(xmf_path, [&](const std::string& tmp) {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out << text;
    out.close();
    if (!out) throw std::runtime_error("cannot write " + tmp);
  });
}

std::string xdmf_path_for(const std::string& h5_path) {
  return std::filesystem::path(h5_path).replace_extension(".xmf").string();
}

}  // namespace io
