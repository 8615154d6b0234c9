from setuptools import find_packages, setup

package_name = 'safety_supervisor'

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
    description='Independent safety supervisor: force envelope, command-loss retreat, caps.',
    license='Apache-2.0',
    tests_require=['pytest'],
    entry_points={
        'console_scripts': [
            'safety_supervisor = safety_supervisor.node:main',
            'safety_ramp_demo = safety_supervisor.ramp_demo:main',
        ],
    },
)
