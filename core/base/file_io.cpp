#include "core/base/file_io.h"

#include <cerrno>
#include <cstring>
#include <fcntl.h>
#include <string>
#include <unistd.h>

namespace cl {

Status write_file(const std::filesystem::path& path, std::string_view bytes) {
    const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd < 0)
        return io_error(path.string(), std::string("cannot write: ") + std::strerror(errno));
    for (size_t done = 0; done < bytes.size();) {
        const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) {
            const std::string why = n < 0 ? std::strerror(errno) : "nothing written";
            ::close(fd);
            return io_error(path.string(), "cannot write: " + why);
        }
        done += size_t(n);
    }
    if (::close(fd) != 0)
        return io_error(path.string(), std::string("cannot write: ") + std::strerror(errno));
    return Ok{};
}

} // namespace cl
