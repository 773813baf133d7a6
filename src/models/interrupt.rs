//! Cooperative interruption of long library calls: a caller (the Python package, whose Ctrl-C
//! must stop a fit of 200,000 rows or a locus over a million values) installs a check for the
//! current thread with [`while_checking`] (`pulloff::models::while_checking`), and the loops of
//! fits and loci poll it once per data row or requested value. Nothing is checked unless a
//! caller installed a check, so the command and the library's other callers see no change.

use std::cell::RefCell;

use super::ModelError;

/// A thread's check: true once the call should stop (it stays true from then on, the caller's
/// business).
type Check = Box<dyn Fn() -> bool>;

thread_local! {
    static CHECK: RefCell<Option<Check>> = const { RefCell::new(None) };
}

/// Runs `f` with `check` polled by the fit and locus loops it reaches on this thread; a check
/// that returns true makes them fail with [`ModelError::Interrupted`] (a fit with its solver's
/// error). The check should be cheap (it is called for every data row and requested value) and
/// decide itself how often to do real work. The previous check, if any, is restored after.
pub fn while_checking<R>(check: impl Fn() -> bool + 'static, f: impl FnOnce() -> R) -> R {
    struct Restore(Option<Check>);
    impl Drop for Restore {
        fn drop(&mut self) {
            let previous = self.0.take();
            CHECK.with(|c| *c.borrow_mut() = previous);
        }
    }
    let previous = CHECK.with(|c| c.borrow_mut().replace(Box::new(check)));
    let _restore = Restore(previous);
    f()
}

/// Whether this thread has a check installed (a caller that runs work on other threads then
/// polls it itself and passes a stop on).
pub(crate) fn installed() -> bool {
    CHECK.with(|c| c.borrow().is_some())
}

/// Err([`ModelError::Interrupted`]) when this thread's check (if any) says to stop. The check is
/// taken out while it runs, so that it may itself call into the library.
pub(crate) fn poll() -> Result<(), ModelError> {
    let Some(check) = CHECK.with(|c| c.borrow_mut().take()) else {
        return Ok(());
    };
    let stop = check();
    CHECK.with(|c| {
        let mut slot = c.borrow_mut();
        if slot.is_none() {
            *slot = Some(check);
        }
    });
    if stop {
        Err(ModelError::Interrupted)
    } else {
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use std::cell::Cell;
    use std::rc::Rc;

    use super::*;

    #[test]
    fn polls_only_inside_and_restores_the_previous_check() {
        assert!(poll().is_ok());
        let calls = Rc::new(Cell::new(0));
        let counted = calls.clone();
        let inner = while_checking(
            move || {
                counted.set(counted.get() + 1);
                counted.get() >= 2
            },
            || {
                let first = poll().is_ok();
                let second = matches!(poll(), Err(ModelError::Interrupted));
                let nested = while_checking(|| false, poll).is_ok();
                (first, second, nested, poll().is_err())
            },
        );
        assert_eq!(inner, (true, true, true, true));
        assert_eq!(calls.get(), 3);
        assert!(poll().is_ok());
    }
}
