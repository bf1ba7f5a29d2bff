/* The file-backed flash medium (see flash_file.h). */
#ifndef _POSIX_C_SOURCE
#define _POSIX_C_SOURCE 200809L /* pread, pwrite, fsync, O_CLOEXEC (POSIX.1-2008) */
#endif
#include "flash_file.h"

#include <errno.h>
#include <fcntl.h>
#include <stdbool.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/types.h>
#include <unistd.h>

enum {
    IO_CHUNK = 256,      /* stack buffer for erase fills and the erased-check */
    PATH_BYTES = 4096    /* the temporary file's name: path + ".new" */
};

static int ff_read(void *ctx, uint32_t offset, uint8_t *dst, uint32_t len);
static int ff_erase_page(void *ctx, uint32_t page);
static int ff_program(void *ctx, uint32_t offset, const uint8_t *src, uint32_t len);

/* pread/pwrite may transfer less than asked and may be interrupted: loop until done. A read
 * at end of file (0 bytes) is an error here, since the file's size was checked at open. */
static int read_all(int fd, uint32_t offset, uint8_t *dst, uint32_t len)
{
    uint32_t done = 0U;
    while (done < len) {
        const uint32_t rest = len - done;
        ssize_t r = pread(fd, &dst[done], (size_t)rest, (off_t)offset + (off_t)done);
        if ((r < 0) && (errno == EINTR)) {
            continue;
        }
        if (r <= 0) {
            return HDC_FLASH_E_IO;
        }
        done += (uint32_t)r;
    }
    return HDC_FLASH_OK;
}

static int write_all(int fd, uint32_t offset, const uint8_t *src, uint32_t len)
{
    uint32_t done = 0U;
    while (done < len) {
        const uint32_t rest = len - done;
        ssize_t w = pwrite(fd, &src[done], (size_t)rest, (off_t)offset + (off_t)done);
        if ((w < 0) && (errno == EINTR)) {
            continue;
        }
        if (w <= 0) {
            return HDC_FLASH_E_IO;
        }
        done += (uint32_t)w;
    }
    return HDC_FLASH_OK;
}

/* Fills [offset, offset + len) with 0xFF. */
static int fill_erased(int fd, uint32_t offset, uint32_t len)
{
    uint8_t ones[IO_CHUNK];
    uint32_t off;
    uint32_t n;
    (void)memset(ones, 0xFF, sizeof(ones));
    for (off = 0U; off < len; off += n) {
        const uint32_t rest = len - off;
        n = (rest < (uint32_t)IO_CHUNK) ? rest : (uint32_t)IO_CHUNK;
        if (write_all(fd, offset + off, ones, n) != (int)HDC_FLASH_OK) {
            return HDC_FLASH_E_IO;
        }
    }
    return HDC_FLASH_OK;
}

static int durable(int fd)
{
    while (fsync(fd) != 0) {
        if (errno != EINTR) {
            return HDC_FLASH_E_IO;
        }
    }
    return HDC_FLASH_OK;
}

static int ff_read(void *ctx, uint32_t offset, uint8_t *dst, uint32_t len)
{
    const hdc_flash_file *ff = (const hdc_flash_file *)ctx;
    if ((ff == NULL) || (ff->fd < 0)) {
        return HDC_FLASH_E_IO;
    }
    if ((offset > ff->size) || (len > (ff->size - offset)) || ((dst == NULL) && (len > 0U))) {
        return HDC_FLASH_E_RANGE;
    }
    return read_all(ff->fd, offset, dst, len);
}

static int ff_erase_page(void *ctx, uint32_t page)
{
    const hdc_flash_file *ff = (const hdc_flash_file *)ctx;
    if ((ff == NULL) || (ff->fd < 0)) {
        return HDC_FLASH_E_IO;
    }
    if (page >= ff->page_count) {
        return HDC_FLASH_E_RANGE;
    }
    if (fill_erased(ff->fd, page * ff->page_size, ff->page_size) != (int)HDC_FLASH_OK) {
        return HDC_FLASH_E_IO;
    }
    return durable(ff->fd);
}

static int ff_program(void *ctx, uint32_t offset, const uint8_t *src, uint32_t len)
{
    const hdc_flash_file *ff = (const hdc_flash_file *)ctx;
    uint8_t cur[IO_CHUNK];
    uint32_t off;
    uint32_t n;
    uint32_t i;
    if ((ff == NULL) || (ff->fd < 0)) {
        return HDC_FLASH_E_IO;
    }
    if ((offset > ff->size) || (len > (ff->size - offset)) || ((src == NULL) && (len > 0U))) {
        return HDC_FLASH_E_RANGE;
    }
    if (((offset % (uint32_t)HDC_FLASH_FILE_WRITE_UNIT) != 0U)
        || ((len % (uint32_t)HDC_FLASH_FILE_WRITE_UNIT) != 0U)) {
        return HDC_FLASH_E_ALIGN;
    }
    /* NOR: every target byte must be erased, checked in full before anything is written,
     * so a refused program leaves the file as it was (as the flash controller does). */
    for (off = 0U; off < len; off += n) {
        const uint32_t rest = len - off;
        n = (rest < (uint32_t)IO_CHUNK) ? rest : (uint32_t)IO_CHUNK;
        if (read_all(ff->fd, offset + off, cur, n) != (int)HDC_FLASH_OK) {
            return HDC_FLASH_E_IO;
        }
        for (i = 0U; i < n; ++i) {
            if (cur[i] != 0xFFU) {
                return HDC_FLASH_E_NOT_ERASED;
            }
        }
    }
    if (len == 0U) {
        return HDC_FLASH_OK;
    }
    if (write_all(ff->fd, offset, src, len) != (int)HDC_FLASH_OK) {
        return HDC_FLASH_E_IO;
    }
    return durable(ff->fd);
}

/* The "lowbias32" integer hash, as ram_flash.c: noise bytes of a torn op from the address. */
static uint8_t tear_noise(uint32_t addr)
{
    uint32_t h = addr ^ 0x9E3779B9U;
    h ^= h >> 16;
    h *= 0x7FEB352DU;
    h ^= h >> 15;
    h *= 0x846CA68BU;
    h ^= h >> 16;
    return (uint8_t)(h >> 8);
}

/* Rewrites [offset, offset + len) byte by byte as keep(old) | set or keep(old) & clear. */
static int tear_bytes(const hdc_flash_file *ff, uint32_t offset, uint32_t len, bool erase)
{
    uint8_t cur[IO_CHUNK];
    uint32_t off;
    uint32_t n;
    uint32_t i;
    for (off = 0U; off < len; off += n) {
        const uint32_t rest = len - off;
        n = (rest < (uint32_t)IO_CHUNK) ? rest : (uint32_t)IO_CHUNK;
        if (read_all(ff->fd, offset + off, cur, n) != (int)HDC_FLASH_OK) {
            return HDC_FLASH_E_IO;
        }
        for (i = 0U; i < n; ++i) {
            const uint8_t x = tear_noise(offset + off + i);
            cur[i] = erase ? (uint8_t)(cur[i] | x) : (uint8_t)(cur[i] & x);
        }
        if (write_all(ff->fd, offset + off, cur, n) != (int)HDC_FLASH_OK) {
            return HDC_FLASH_E_IO;
        }
    }
    return HDC_FLASH_OK;
}

int hdc_flash_file_tear_erase(hdc_flash_file *ff, uint32_t page)
{
    uint32_t base;
    uint32_t half;
    if ((ff == NULL) || (ff->fd < 0)) {
        return HDC_FLASH_E_IO;
    }
    if (page >= ff->page_count) {
        return HDC_FLASH_E_RANGE;
    }
    base = page * ff->page_size;
    half = ff->page_size / 2U;
    if ((fill_erased(ff->fd, base, half) != (int)HDC_FLASH_OK)
        || (tear_bytes(ff, base + half, ff->page_size - half, true) != (int)HDC_FLASH_OK)) {
        return HDC_FLASH_E_IO;
    }
    return durable(ff->fd);
}

int hdc_flash_file_tear_program(hdc_flash_file *ff, uint32_t offset, const uint8_t *src,
                                uint32_t len)
{
    const uint32_t unit = (uint32_t)HDC_FLASH_FILE_WRITE_UNIT;
    uint32_t done;
    if ((ff == NULL) || (ff->fd < 0)) {
        return HDC_FLASH_E_IO;
    }
    if ((offset > ff->size) || (len > (ff->size - offset)) || (src == NULL) || (len == 0U)) {
        return HDC_FLASH_E_RANGE;
    }
    if (((offset % unit) != 0U) || ((len % unit) != 0U)) {
        return HDC_FLASH_E_ALIGN;
    }
    done = ((len / unit) / 2U) * unit;
    if ((done > 0U) && (write_all(ff->fd, offset, src, done) != (int)HDC_FLASH_OK)) {
        return HDC_FLASH_E_IO;
    }
    if (tear_bytes(ff, offset + done, unit, false) != (int)HDC_FLASH_OK) {
        return HDC_FLASH_E_IO;
    }
    return durable(ff->fd);
}

/* A new medium appears whole or not at all: it is written erased to path.new, synced and
 * renamed over path (atomic on POSIX), then the directory is synced so the name survives a
 * crash. A process killed half-way leaves only path.new, never a short store file that the
 * size check would then refuse for ever. */
static int create_erased(const char *path, uint32_t size)
{
    char tmp[PATH_BYTES];
    char dir[PATH_BYTES];
    const char *slash;
    int fd;
    int dfd;
    int rc;
    size_t n = strlen(path);
    if ((n + sizeof(".new")) > sizeof(tmp)) {
        (void)fprintf(stderr, "flash file: path too long: %s\n", path);
        return HDC_FLASH_E_RANGE;
    }
    (void)memcpy(tmp, path, n);
    (void)memcpy(&tmp[n], ".new", sizeof(".new"));
    fd = open(tmp, O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, S_IRUSR | S_IWUSR | S_IRGRP | S_IROTH);
    if (fd < 0) {
        (void)fprintf(stderr, "flash file: cannot create %s: %s\n", tmp, strerror(errno));
        return HDC_FLASH_E_IO;
    }
    rc = fill_erased(fd, 0U, size);
    if (rc == (int)HDC_FLASH_OK) {
        rc = durable(fd);
    }
    if ((close(fd) != 0) && (rc == (int)HDC_FLASH_OK)) {
        rc = HDC_FLASH_E_IO;
    }
    if ((rc == (int)HDC_FLASH_OK) && (rename(tmp, path) != 0)) {
        rc = HDC_FLASH_E_IO;
    }
    if (rc != (int)HDC_FLASH_OK) {
        (void)fprintf(stderr, "flash file: cannot create %s: %s\n", path, strerror(errno));
        (void)unlink(tmp);
        return rc;
    }
    slash = strrchr(path, '/');
    if (slash == NULL) {
        dir[0] = '.';
        dir[1] = '\0';
    } else {
        n = strlen(path) - strlen(slash); /* the directory part: slash points into path */
        n = (n == 0U) ? 1U : n; /* "/file": the root directory */
        (void)memcpy(dir, path, n);
        dir[n] = '\0';
    }
    dfd = open(dir, O_RDONLY | O_CLOEXEC);
    if (dfd >= 0) {
        (void)durable(dfd); /* best effort: some file systems refuse fsync on a directory */
        (void)close(dfd);
    }
    return HDC_FLASH_OK;
}

int hdc_flash_file_open(hdc_flash_file *ff, hdc_flash *flash, const char *path,
                        uint32_t page_size, uint32_t page_count)
{
    static const hdc_flash_ops FLASH_FILE_OPS = {ff_read, ff_erase_page, ff_program};
    struct stat st;
    uint32_t size;
    int fd;
    int rc;
    int err;
    if ((ff == NULL) || (flash == NULL) || (path == NULL)) {
        return HDC_FLASH_E_RANGE;
    }
    ff->fd = -1;
    /* The size must fit a 32-bit off_t too (0x7FFFFFFF), for 32-bit hosts. */
    if ((page_size == 0U) || (page_count == 0U)
        || ((page_size % (uint32_t)HDC_FLASH_FILE_WRITE_UNIT) != 0U)
        || (page_size > (0x7FFFFFFFUL / page_count))) {
        (void)fprintf(stderr, "flash file: unusable geometry %lu x %lu\n", (unsigned long)page_size,
                (unsigned long)page_count);
        return HDC_FLASH_E_RANGE;
    }
    size = page_size * page_count;
    fd = open(path, O_RDWR | O_CLOEXEC);
    if ((fd < 0) && (errno == ENOENT)) {
        rc = create_erased(path, size);
        if (rc != (int)HDC_FLASH_OK) {
            return rc;
        }
        fd = open(path, O_RDWR | O_CLOEXEC);
    }
    if (fd < 0) {
        err = errno; /* before fprintf, which may change it */
        (void)fprintf(stderr, "flash file: cannot open %s: %s\n", path, strerror(err));
        errno = err;
        /* a directory there is "not a store file", like a file of the wrong size */
        return (err == EISDIR) ? HDC_FLASH_E_RANGE : HDC_FLASH_E_IO;
    }
    if (fstat(fd, &st) != 0) {
        (void)fprintf(stderr, "flash file: cannot stat %s: %s\n", path, strerror(errno));
        (void)close(fd);
        return HDC_FLASH_E_IO;
    }
    if (!S_ISREG(st.st_mode) || (st.st_size != (off_t)size)) {
        (void)fprintf(stderr, "flash file: %s is not a %lu-byte store (%lu x %lu pages); left as is\n",
                path, (unsigned long)size, (unsigned long)page_count, (unsigned long)page_size);
        (void)close(fd);
        return HDC_FLASH_E_RANGE;
    }
    ff->fd = fd;
    ff->size = size;
    ff->page_size = page_size;
    ff->page_count = page_count;
    flash->ops = &FLASH_FILE_OPS;
    flash->ctx = ff;
    flash->page_size = page_size;
    flash->page_count = page_count;
    flash->write_unit = (uint32_t)HDC_FLASH_FILE_WRITE_UNIT;
    return HDC_FLASH_OK;
}

void hdc_flash_file_close(hdc_flash_file *ff)
{
    if ((ff != NULL) && (ff->fd >= 0)) {
        (void)close(ff->fd);
        ff->fd = -1;
    }
}
