// The test oracle for .pvd collections: parsed with VTK's own XML parser, as ParaView does,
// independently of io's reader, and checked for the structure ParaView expects.
#pragma once

#include <gtest/gtest.h>
#include <vtkNew.h>
#include <vtkXMLDataElement.h>
#include <vtkXMLDataParser.h>

#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

namespace sph::test {

struct PvdEntry {
  double time;
  std::string file;
};

// Parses the .pvd as XML (with VTK's parser, as ParaView does) and returns its DataSets.
inline std::vector<PvdEntry> parse_pvd(const std::filesystem::path& file) {
  vtkNew<vtkXMLDataParser> parser;
  parser->SetFileName(file.c_str());
  EXPECT_EQ(parser->Parse(), 1) << file << " is not valid XML";
  vtkXMLDataElement* root = parser->GetRootElement();
  std::vector<PvdEntry> out;
  if (!root) {
    ADD_FAILURE() << "no root element";
    return out;
  }
  EXPECT_STREQ(root->GetName(), "VTKFile");
  EXPECT_STREQ(root->GetAttribute("type"), "Collection");
  EXPECT_EQ(root->GetNumberOfNestedElements(), 1);
  vtkXMLDataElement* collection = root->FindNestedElementWithName("Collection");
  if (!collection) {
    ADD_FAILURE() << "no Collection element";
    return out;
  }
  for (int i = 0; i < collection->GetNumberOfNestedElements(); ++i) {
    vtkXMLDataElement* e = collection->GetNestedElement(i);
    EXPECT_STREQ(e->GetName(), "DataSet");
    const char* t = e->GetAttribute("timestep");
    const char* f = e->GetAttribute("file");
    if (!t || !f) {
      ADD_FAILURE() << "DataSet " << i << " lacks timestep or file";
      continue;
    }
    char* end = nullptr;
    const double time = std::strtod(t, &end);
    EXPECT_EQ(*end, '\0') << "timestep \"" << t << "\" is not a plain number";
    out.push_back({time, f});
  }
  return out;
}

}  // namespace sph::test
