from setuptools import find_packages, setup

package_name = 'dimc_controller'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='RUS stack maintainers',
    maintainer_email='maintainers@rus-stack.invalid',
    description='DIMC: Find / Hold image-motion control, the robot self-probe, the task view.',
    license='Apache-2.0',
    tests_require=['pytest'],
    entry_points={
        'console_scripts': [
            'dimc_controller = dimc_controller.node:main',
            'dimc_self_probe = dimc_controller.self_probe_node:main',
            'dimc_assemble = dimc_controller.assemble:main',
        ],
    },
)
