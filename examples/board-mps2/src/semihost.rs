//! The host link over ARM semihosting: the QEMU process's standard input and output, opened
//! as the special file `:tt`. The only `unsafe` of the board: the semihosting calls (a `bkpt
//! 0xab` with a parameter block), each on buffers that live across the call.

use cortex_m_semihosting::nr;

/// Standard input and output of the host.
pub struct Link {
    stdin: usize,
    stdout: usize,
}

fn open(mode: usize) -> Option<usize> {
    let name = b":tt\0";
    // SAFETY: SYS_OPEN reads `name.len() - 1` bytes from `name`, which is 'static.
    let fd = unsafe {
        cortex_m_semihosting::syscall(nr::OPEN, &[name.as_ptr() as usize, mode, name.len() - 1])
    };
    (fd as isize >= 0).then_some(fd)
}

impl Link {
    /// Opens standard input (read) and output (write).
    pub fn open() -> Option<Link> {
        Some(Link {
            stdin: open(nr::open::R_BINARY)?,
            stdout: open(nr::open::W_TRUNC)?,
        })
    }

    /// Fills `buf` from standard input; false at end of input (or on an error).
    pub fn read_exact(&mut self, buf: &mut [u8]) -> bool {
        let mut done = 0;
        while done < buf.len() {
            let Some(rest) = buf.get_mut(done..) else {
                return false;
            };
            // SAFETY: SYS_READ writes at most `rest.len()` bytes into `rest`, which is borrowed
            // mutably for the call. It returns the number of bytes NOT read.
            let left = unsafe {
                cortex_m_semihosting::syscall(
                    nr::READ,
                    &[self.stdin, rest.as_mut_ptr() as usize, rest.len()],
                )
            };
            if left >= rest.len() {
                return false; // nothing read: end of input
            }
            done += rest.len() - left;
        }
        true
    }

    /// Writes all of `buf` to standard output.
    pub fn write(&mut self, buf: &[u8]) -> Result<(), ()> {
        let mut done = 0;
        while done < buf.len() {
            let Some(rest) = buf.get(done..) else {
                return Err(());
            };
            // SAFETY: SYS_WRITE reads at most `rest.len()` bytes from `rest`. It returns the
            // number of bytes NOT written.
            let left = unsafe {
                cortex_m_semihosting::syscall(
                    nr::WRITE,
                    &[self.stdout, rest.as_ptr() as usize, rest.len()],
                )
            };
            if left >= rest.len() {
                return Err(());
            }
            done += rest.len() - left;
        }
        Ok(())
    }
}
