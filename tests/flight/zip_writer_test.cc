#include "flight/zip_writer.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>

#include "core/error.h"
#include "tests/flight/flight_fixture.h"
#include "tests/flight/test_readers.h"

namespace offsite {
namespace {

using namespace testing_flight;

TEST(ZipWriter, Crc32CheckValue) {
  // The standard CRC-32 check value of "123456789".
  EXPECT_EQ(Crc32("123456789", 9), 0xCBF43926u);
  EXPECT_EQ(Crc32("", 0), 0u);
  // Incremental use equals one pass.
  EXPECT_EQ(Crc32("6789", 4, Crc32("12345", 5)), 0xCBF43926u);
}

TEST(ZipWriter, StoredArchiveRoundTripsAndIsDeterministic) {
  const std::vector<ZipEntry> entries = {{"wpmz/template.kml", "<kml>a</kml>\n"},
                                         {"wpmz/waylines.wpml", std::string(1000, 'x')},
                                         {"empty.txt", ""}};
  const std::string zip = BuildStoredZip(entries);
  EXPECT_EQ(zip, BuildStoredZip(entries));
  const auto read = ReadStoredZip(zip);
  ASSERT_EQ(read.size(), 3u);
  EXPECT_EQ(read.at("wpmz/template.kml"), "<kml>a</kml>\n");
  EXPECT_EQ(read.at("wpmz/waylines.wpml"), std::string(1000, 'x'));
  // End-of-central-directory record: signature, 3 entries.
  const size_t eocd = zip.size() - 22;
  EXPECT_EQ(Le32(zip, eocd), 0x06054b50u);
  EXPECT_EQ(Le16(zip, eocd + 10), 3u);
  EXPECT_THROW(BuildStoredZip({{"../evil", "x"}}), Error);
  EXPECT_THROW(BuildStoredZip({{"/abs", "x"}}), Error);

  // An independent reader: Python's zipfile checks every CRC and the central directory.
  if (std::system("python3 -c 'import zipfile' > /dev/null 2>&1") != 0) GTEST_SKIP() << "no python3";
  const std::string path = TempDir("zip") + ".zip";
  {
    std::ofstream f(path, std::ios::binary);
    f.write(zip.data(), zip.size());
  }
  const std::string cmd =
      "python3 -c \"import zipfile,sys; z=zipfile.ZipFile(sys.argv[1]); "
      "assert z.testzip() is None; "
      "assert z.namelist()==['wpmz/template.kml','wpmz/waylines.wpml','empty.txt']; "
      "assert z.read('wpmz/template.kml')==b'<kml>a</kml>\\n'\" " + path;
  EXPECT_EQ(std::system(cmd.c_str()), 0);
  std::remove(path.c_str());
}

}  // namespace
}  // namespace offsite
