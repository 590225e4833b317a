// SPDX-License-Identifier: MIT
// XDMF 3 text for the grain fields of a run file.
#include "io/detail/xdmf.h"

#include "core/format.h"
#include "io/detail/layout.h"

namespace cratersim::io::detail {

namespace {

std::string xml_escape(const std::string& s)
{
    std::string out;
    for (char c : s) {
        switch (c) {
            case '&': out += "&amp;"; break;
            case '<': out += "&lt;"; break;
            case '>': out += "&gt;"; break;
            case '"': out += "&quot;"; break;
            case '\'': out += "&apos;"; break;
            default: out += c;
        }
    }
    return out;
}

class Document {
public:
    explicit Document(std::string h5_name) : h5_(xml_escape(h5_name)) {}

    void line(int indent, const std::string& text)
    {
        out_ += std::string(static_cast<std::size_t>(indent), ' ') + text + "\n";
    }

    /// A Polyvertex grid over the grain field stored at `group` (e.g. `/grains`).
    void grain_grid(int indent, const std::string& name, const std::string& group, const GrainField& g)
    {
        const std::string n = std::to_string(g.size());
        line(indent, "<Grid Name=\"" + xml_escape(name) + "\" GridType=\"Uniform\">");
        line(indent + 2, "<Time Value=\"" + format_number(g.time_s) + "\"/>");
        line(indent + 2,
             "<Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" + n + "\" NodesPerElement=\"1\"/>");
        line(indent + 2, "<Geometry GeometryType=\"XYZ\">");
        item(indent + 4, n + " 3", "Float", 8, group + "/" + kPositionDataset);
        line(indent + 2, "</Geometry>");
        attribute(indent + 2, kRadiusDataset, "Scalar", n, "Float", 8, group);
        attribute(indent + 2, kVelocityDataset, "Vector", n + " 3", "Float", 8, group);
        attribute(indent + 2, kAngularVelocityDataset, "Vector", n + " 3", "Float", 8, group);
        attribute(indent + 2, kMaterialIdDataset, "Scalar", n, "UChar", 1, group);
        line(indent, "</Grid>");
    }

    std::string str() const { return out_; }

private:
    void item(int indent, const std::string& dims, const char* type, int precision, const std::string& dataset)
    {
        line(indent, "<DataItem Dimensions=\"" + dims + "\" NumberType=\"" + type + "\" Precision=\"" +
                         std::to_string(precision) + "\" Format=\"HDF\">" + h5_ + ":" + xml_escape(dataset) +
                         "</DataItem>");
    }
    void attribute(int indent, const char* name, const char* kind, const std::string& dims, const char* type,
                   int precision, const std::string& group)
    {
        line(indent, std::string("<Attribute Name=\"") + name + "\" AttributeType=\"" + kind + "\" Center=\"Node\">");
        item(indent + 2, dims, type, precision, group + "/" + name);
        line(indent, "</Attribute>");
    }

    std::string h5_;
    std::string out_;
};

}  // namespace

std::string xdmf_document(const RunFile& run, const std::string& h5_name)
{
    Document d(h5_name);
    d.line(0, "<?xml version=\"1.0\" encoding=\"UTF-8\"?>");
    d.line(0, "<!DOCTYPE Xdmf SYSTEM \"Xdmf.dtd\" []>");
    d.line(0, "<Xdmf Version=\"3.0\" xmlns:xi=\"http://www.w3.org/2001/XInclude\">");
    d.line(2, "<Domain>");
    if (run.bed && run.bed->size() > 0) d.grain_grid(4, "bed", "/bed", *run.bed);
    if (run.grains && run.grains->size() > 0) d.grain_grid(4, "grains", "/grains", *run.grains);
    bool any_snapshot = false;
    for (std::size_t i = 0; i < run.snapshots.size(); ++i) {
        if (run.snapshots[i].size() == 0) continue;
        if (!any_snapshot) d.line(4, "<Grid Name=\"snapshots\" GridType=\"Collection\" CollectionType=\"Temporal\">");
        any_snapshot = true;
        const std::string name = snapshot_name(i);
        d.grain_grid(6, "snapshot_" + name, "/snapshots/" + name, run.snapshots[i]);
    }
    if (any_snapshot) d.line(4, "</Grid>");
    d.line(2, "</Domain>");
    d.line(0, "</Xdmf>");
    return d.str();
}

}  // namespace cratersim::io::detail
