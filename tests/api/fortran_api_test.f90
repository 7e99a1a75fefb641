! SPDX-License-Identifier: Apache-2.0
! The Fortran module, tested from Fortran: the array kinds a solver has
! (character(1), integer(int8), real(4), RGB/RGBA bytes) render and write; a
! wrongly shaped array or bad argument gives ierr /= 0 and a message.
program fortran_api_test
  use kiln
  use, intrinsic :: iso_c_binding, only: c_ptr, c_float, c_char
  use, intrinsic :: iso_fortran_env, only: int8
  implicit none
  type(c_ptr) :: s
  type(kiln_view) :: view
  type(kiln_brick) :: brick
  real(c_float) :: density(10, 10, 10), table(4, 0:255), tf(5, 2), wrong(9, 10, 10)
  character(kind=c_char) :: bytes(10, 10, 10)
  integer(int8) :: scaled(10, 10, 10), rgb(3, 10, 10, 10), rgba(4, 10, 10, 10)
  integer :: ierr, failures, i
  character(len=256) :: root

  failures = 0
  call get_command_argument(1, root)
  call kiln_view_init(view, 'fortran')
  view%width = 16; view%height = 16
  view%eye = [0.5d0, -3d0, 0.5d0]; view%look_at = 0.5d0
  view%step = 1d0 / 16; view%opacity_unit_length = 1d0 / 8
  call kiln_brick_init(brick)
  brick%size = 8; brick%cell_size = 1d0 / 8
  density = 0.5; bytes = char(128); scaled = 100_int8; rgb = 90_int8; rgba = 60_int8
  do i = 0, 255
    table(:, i) = [1.0, 0.5, 0.25, i / 255.0]
  end do
  tf = reshape([0.0, 1.0, 1.0, 1.0, 0.0, 1.0, 1.0, 0.5, 0.0, 0.5], [5, 2])

  call kiln_open(s, trim(root), 0, 1, 1, ierr); call expect(ierr == 0, 'open')
  call kiln_begin_dump(s, 3, ierr); call expect(ierr == 0, 'begin')
  call kiln_render(s, view, brick, density, 0.0, 1.0, tf, ierr); call expect(ierr == 0, 'real(4) cells')
  view%id = 1; call kiln_view_set_name(view, 'bytes')
  call kiln_render(s, view, brick, bytes, table, ierr); call expect(ierr == 0, 'character(1) cells')
  view%id = 2; call kiln_view_set_name(view, 'int8')
  call kiln_render(s, view, brick, scaled, table, ierr); call expect(ierr == 0, 'integer(int8) cells')
  view%id = 3; call kiln_view_set_name(view, 'rgb')
  call kiln_render_color(s, view, brick, rgb, ierr, opacity=0.5); call expect(ierr == 0, 'RGB cells')
  view%id = 4; call kiln_view_set_name(view, 'rgba')
  call kiln_render_color(s, view, brick, rgba, ierr); call expect(ierr == 0, 'RGBA cells')

  ! Bad input: an error and a message, the program goes on.
  call kiln_render(s, view, brick, wrong, 0.0, 1.0, tf, ierr)
  call expect(ierr /= 0 .and. index(kiln_last_error(), 'cell array is 9 10 10') > 0, 'wrong shape')
  view%step = 0d0
  call kiln_render(s, view, brick, density, 0.0, 1.0, tf, ierr)
  call expect(ierr == KILN_ERROR_INVALID_ARGUMENT .and. index(kiln_last_error(), 'step 0') > 0, 'step 0')
  call kiln_end_dump(s, ierr); call expect(ierr == 0, 'end')
  call kiln_close(s, ierr); call expect(ierr == 0, 'close')

  if (failures > 0) then
    print '(a,i0,a)', 'fortran_api_test: FAILED (', failures, ' failures)'
    error stop 1
  end if
  print '(a)', 'fortran_api_test: passed'

contains

  subroutine expect(ok, what)
    logical, intent(in) :: ok
    character(*), intent(in) :: what
    if (.not. ok) then
      print '(a,a,a,a)', 'fortran_api_test: ', what, ' failed: ', kiln_last_error()
      failures = failures + 1
    end if
  end subroutine

end program fortran_api_test
